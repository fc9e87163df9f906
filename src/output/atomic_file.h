/* SPDX-License-Identifier: Apache-2.0 */
/* Files that are either the old or the new content after a power cut:
 * write a temporary beside the target, fsync it, rename it over the target,
 * fsync the directory (the rename itself is durable only then). */
#ifndef RADALIGN_ATOMIC_FILE_H
#define RADALIGN_ATOMIC_FILE_H

#include <stddef.h>

/* dir/name := buf[0..len). 0, or -errno with the failing step in err. */
int ra_write_atomic(const char *dir, const char *name, const void *buf, size_t len, char *err, size_t errlen);

#endif
