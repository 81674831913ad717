/* Limits every layer shares. A device (drivers/) is named after the joint or
 * sensor of the model (core/) whose data it carries, and the daemon matches
 * the two by name: one limit for both. */
#ifndef CONTACTD_COMMON_LIMITS_H
#define CONTACTD_COMMON_LIMITS_H

#define CD_NAME_MAX 64 /* a joint's, link's, sensor's or device's name, NUL included */

#endif
