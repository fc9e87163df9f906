/* SPDX-License-Identifier: Apache-2.0 */
/* Units: angles are radians inside the library, degrees at its edges
 * (configuration, reports, the command line). */
#ifndef RADALIGN_UTIL_UNITS_H
#define RADALIGN_UTIL_UNITS_H

#include <math.h>

#define RA_DEG (M_PI / 180.0) /* radians in one degree: x_deg * RA_DEG is x in radians */
#define RA_RAD2DEG (180.0 / M_PI) /* degrees in one radian */

#endif
