/* SPDX-License-Identifier: Apache-2.0 */
/* The monotonic clock: timeouts, the event loop's schedule, how long a
 * step took. Data time (the sensors' timestamps) never comes from here. */
#ifndef RADALIGN_UTIL_CLOCK_H
#define RADALIGN_UTIL_CLOCK_H

#include <stdint.h>

int64_t ra_mono_ns(void);
double ra_mono_s(void);
double ra_mono_ms(void);

#endif
