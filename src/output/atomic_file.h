/* SPDX-License-Identifier: Apache-2.0 */
/* Files that are either the old or the new content after a power cut:
 * write a temporary beside the target, fsync it, rename it over the target,
 * fsync the directory (the rename itself is durable only then).
 *
 * The temporary is .NAME.XXXXXXXXXXXX.tmp (12 random hex digits), created
 * with O_EXCL|O_NOFOLLOW and mode 0600, and given its final mode (0644
 * less the umask) only once complete: a file or link someone planted in
 * the directory is never opened, written or followed, and two writers of
 * one name each have their own temporary (the last rename wins, whole).
 * A symbolic link, directory or special file at DIR/NAME itself is
 * refused, not replaced. A crash (kill -9, a power cut) leaves DIR/NAME
 * old or new, never partial; at most a temporary beside it (swept by
 * ra_atomic_sweep where one process owns the directory). */
#ifndef RADALIGN_ATOMIC_FILE_H
#define RADALIGN_ATOMIC_FILE_H

#include <stddef.h>

/* dir/name := buf[0..len). 0, or -errno with the failing step and path in
 * err: -ELOOP a symbolic link at dir/name, -EISDIR a directory, -EINVAL a
 * FIFO, socket or device (or a name with '/'), else the system call's. */
int ra_write_atomic(const char *dir, const char *name, const void *buf, size_t len, char *err, size_t errlen);

/* Removes the temporaries of name that a crashed writer left in dir (only
 * regular files named exactly as ra_write_atomic names them). Call only
 * where no other process writes name in dir (the daemon, under its lock).
 * The count removed, or -errno. */
int ra_atomic_sweep(const char *dir, const char *name);

#endif
