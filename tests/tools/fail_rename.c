/* SPDX-License-Identifier: Apache-2.0 */
/* An LD_PRELOAD shim for the tests: renameat(2) onto the name in
 * $RADALIGN_FAIL_RENAME fails with EIO, as a disk that fails under the
 * writer would; every other call is the C library's. It lets a test stop
 * a run between the files it writes, at any one of them, through the
 * program's own error path (the temporaries' names are random, so nothing
 * can be planted where one will go). */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int renameat(int olddirfd, const char *oldpath, int newdirfd, const char *newpath)
{
	const char *fail = getenv("RADALIGN_FAIL_RENAME");
	const char *base = strrchr(newpath, '/');
	base = base ? base + 1 : newpath;
	if (fail && !strcmp(base, fail)) {
		errno = EIO;
		return -1;
	}
	int (*real)(int, const char *, int, const char *) =
		(int (*)(int, const char *, int, const char *))dlsym(RTLD_NEXT, "renameat");
	if (!real) {
		errno = ENOSYS;
		return -1;
	}
	return real(olddirfd, oldpath, newdirfd, newpath);
}
