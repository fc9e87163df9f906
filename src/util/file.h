/* SPDX-License-Identifier: Apache-2.0 */
/* Whole-file reads. */
#ifndef RADALIGN_UTIL_FILE_H
#define RADALIGN_UTIL_FILE_H

#include <stddef.h>
#include <sys/types.h>

/* The whole file into buf (a directory refused: -EISDIR, "PATH: is a
 * directory"; NUL-terminated, at most cap - 1 bytes). Its
 * length, or -errno (-EFBIG when larger) with err ("PATH: step: why"). */
long ra_read_file(const char *path, char *buf, size_t cap, char *err, size_t errlen);

/* ra_read_file_flags: only a regular file, not through a symbolic link,
 * and never waiting on a FIFO (-EINVAL, -ELOOP): for files in a directory
 * others may write, such as the daemon's state. */
#define RA_READ_REGULAR 1u
long ra_read_file_flags(const char *path, char *buf, size_t cap, unsigned flags, char *err, size_t errlen);

/* The same into a buffer of max + 1 bytes taken here (the caller frees
 * it); *len (may be NULL) its length. NULL with errno and err on failure
 * (EFBIG when the file is larger than max). */
char *ra_read_file_alloc(const char *path, size_t max, size_t *len, char *err, size_t errlen);

/* Up to n bytes from fd into buf, across short reads and EINTR: the count
 * (less than n only at the end of the file), or -errno. */
ssize_t ra_read_full(int fd, void *buf, size_t n);

#endif
