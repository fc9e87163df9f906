/* SPDX-License-Identifier: Apache-2.0 */
#include "harness.h"

int t_passed, t_failed;

int t_finish(void)
{
	printf("%d passed, %d failed\n", t_passed, t_failed);
	return t_failed ? 1 : 0;
}
