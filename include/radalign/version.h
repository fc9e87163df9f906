/* SPDX-License-Identifier: Apache-2.0 */
#ifndef RADALIGN_VERSION_H
#define RADALIGN_VERSION_H
#define RA_VERSION "0.1.0"
#endif
