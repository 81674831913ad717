/* The reference rig's device set as the daemon builds it from config/rig.yaml
 * (7 joint modules and 3 F/T sensors on the four hub frames), for the
 * drivers' tests, HIL helper and benchmark. */
#ifndef CONTACTD_TEST_RIG_DEVSET_H
#define CONTACTD_TEST_RIG_DEVSET_H

#include "drivers/devices.h"

/* Builds the rig's devices on db (config/rig.dbc loaded). calib: the three
 * sensors' 6x6 matrices in the order base_ft, ee_ft, ui_ft, or NULL for a
 * fixed, well-conditioned stand-in. Sample ages: 375 us (three cycles).
 * Returns cd_devset_init's result (0, or negative with err filled). */
int rig_devset(const cd_dbc *db, const double (*calib)[6][6], cd_devset **ds,
               char *err, size_t errsz);

#endif
