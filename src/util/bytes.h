/* SPDX-License-Identifier: Apache-2.0 */
/* Byte packing for the wire formats: UDS is big-endian (ISO 14229); the
 * status frame (its DBC's Intel signals, @1), pcap files and Velodyne
 * packets are little-endian. */
#ifndef RADALIGN_UTIL_BYTES_H
#define RADALIGN_UTIL_BYTES_H

#include <stdint.h>

static inline void ra_put_be16(uint8_t *p, uint16_t v) { p[0] = (uint8_t)(v >> 8), p[1] = (uint8_t)v; }
static inline void ra_put_be32(uint8_t *p, uint32_t v)
{
	ra_put_be16(p, (uint16_t)(v >> 16)), ra_put_be16(p + 2, (uint16_t)v);
}
static inline void ra_put_le16(uint8_t *p, uint16_t v) { p[0] = (uint8_t)v, p[1] = (uint8_t)(v >> 8); }
static inline void ra_put_le32(uint8_t *p, uint32_t v)
{
	ra_put_le16(p, (uint16_t)v), ra_put_le16(p + 2, (uint16_t)(v >> 16));
}
static inline uint16_t ra_get_be16(const uint8_t *p) { return (uint16_t)(p[0] << 8 | p[1]); }
static inline uint32_t ra_get_be32(const uint8_t *p) { return (uint32_t)ra_get_be16(p) << 16 | ra_get_be16(p + 2); }
static inline uint16_t ra_get_le16(const uint8_t *p) { return (uint16_t)(p[0] | p[1] << 8); }
static inline uint32_t ra_get_le32(const uint8_t *p) { return ra_get_le16(p) | (uint32_t)ra_get_le16(p + 2) << 16; }

#endif
