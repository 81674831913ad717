/* Shared by the drivers layer's Check suites (one per test_<name>.c). */
#ifndef CONTACTD_TEST_DRIVERS_SUITES_H
#define CONTACTD_TEST_DRIVERS_SUITES_H
#include <check.h>


/* Repository-relative path of the rig DBC (runners run from the repo root). */
#define RIG_DBC "config/rig.dbc"
#endif
