/* SPDX-License-Identifier: Apache-2.0 */
/* LiDAR packet sources behind one ops struct: a live UDP socket or a pcap
 * file replayed at real-time pace or as fast as possible. The streaming core
 * reads UDP payloads the same way from either and hands data packets to the
 * pure decoder (velodyne.h). */
#ifndef RADALIGN_LIDAR_SOURCE_H
#define RADALIGN_LIDAR_SOURCE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "radalign/tally.h"

/* Largest UDP payload delivered; Velodyne packets are 1206 and 512 bytes. */
#define RA_LIDAR_MAX_PAYLOAD 1500

struct ra_lidar_packet {
	int64_t t_ns;        /* receive time: kernel timestamp, or the pcap record's, ns since the epoch */
	uint32_t src_addr;   /* IPv4 source, host byte order */
	uint16_t src_port, dst_port;
	uint16_t len;
	uint8_t data[RA_LIDAR_MAX_PAYLOAD];
};

struct ra_lidar_stats {
	uint64_t packets;      /* delivered */
	uint64_t bytes;        /* payload bytes delivered */
	uint64_t lost;         /* data packets estimated lost from device-timestamp gaps */
	uint64_t reordered;    /* data packets with a repeated or backwards timestamp */
	uint64_t kernel_drops; /* SO_RXQ_OVFL: datagrams the kernel dropped */
	uint64_t filtered;     /* UDP from another source address or to another port */
	uint64_t wrong_size;   /* UDP neither a data (1206) nor a position (512) packet: live,
				* refused; replay, counted and delivered (the decoder refuses them) */
	uint64_t not_udp;      /* records that are not IPv4/UDP (ARP, IPv6, TCP, ...) */
	uint64_t fragments;    /* IPv4 fragments: skipped, not reassembled */
	uint64_t truncated;    /* payload cut short (snap length) or over RA_LIDAR_MAX_PAYLOAD */
	uint64_t malformed;    /* headers that do not add up (lengths, IHL) */
	uint64_t bad_records;  /* pcap records libpcap could not read (the replay ends there) */
	uint64_t errors;       /* read errors other than EAGAIN */
	uint64_t records;      /* pcap records read (replay) */
	struct ra_tally other_ports; /* the destination ports of the filtered UDP (replay) */
	struct ra_tally sources;     /* the IPv4 sources of the delivered datagrams (replay): two
				      * LiDARs in one capture are two keys */
	struct ra_tally other_sources; /* ... of those left out for their source (replay and live) */
};

struct ra_lidar_source;

struct ra_lidar_source_ops {
	const char *name; /* "udp", "pcap" */
	/* Next UDP payload into *p. 0: a packet; -EAGAIN: none now (live: wait
	 * on fd; paced replay: wait until next_due_ns); -ENODATA: end of the
	 * file; other negative errno: an error (the source stays usable when it can). */
	int (*read)(struct ra_lidar_source *s, struct ra_lidar_packet *p);
	/* A pollable fd, or -1 (file replay). */
	int (*fd)(const struct ra_lidar_source *s);
	/* CLOCK_MONOTONIC time at which the next packet is due, or -1 if unknown/now. */
	int64_t (*next_due_ns)(const struct ra_lidar_source *s);
	void (*close)(struct ra_lidar_source *s);
};

struct ra_lidar_source {
	const struct ra_lidar_source_ops *ops;
	struct ra_lidar_stats stats;
	void *priv;
};

/* pcap replay (drivers/pcap_replay.c): Ethernet (with 802.1Q/802.1ad
 * tags), Linux cooked, raw IP and BSD loopback link types; IPv4 with
 * options; UDP. Timestamps are the records' own, in either mode. */
struct ra_pcap_opts {
	bool realtime;     /* pace to the recorded timestamps (from the first record) */
	double speed;      /* with realtime: recorded seconds per second (0: 1) */
	uint16_t dst_port; /* deliver only UDP to this port; 0: every UDP packet */
	uint32_t src_addr; /* deliver only UDP from this IPv4 source (host order); 0: any */
};
/* 0, or a negative errno with libpcap's reason in err. The source owns
 * what it opens until close. */
int ra_pcap_open(struct ra_lidar_source *s, const char *path, const struct ra_pcap_opts *o,
		 char *err, size_t errlen);
/* The same from a capture in memory (buf must outlive the source). */
int ra_pcap_open_mem(struct ra_lidar_source *s, const void *buf, size_t len,
		     const struct ra_pcap_opts *o, char *err, size_t errlen);

/* libpcap's message for the record that ended the replay with -EIO, or NULL. */
const char *ra_pcap_last_error(const struct ra_lidar_source *s);
/* The capture's link type (a pcap DLT_* value). */
int ra_pcap_linktype(const struct ra_lidar_source *s);
/* Whether ra_frame_udp takes frames of this link type. */
bool ra_frame_linktype_supported(int linktype);
/* Its name ("Ethernet", "Linux cooked", ...), NULL for one it does not take. */
const char *ra_frame_linktype_name(int linktype);

/* One link-layer frame's UDP payload: the parser the replay uses, pure. */
struct ra_udp_view {
	const uint8_t *payload;
	size_t len;
	uint32_t src_addr, dst_addr; /* host byte order */
	uint16_t src_port, dst_port;
};
enum ra_frame_verdict {
	RA_FRAME_UDP = 0,
	RA_FRAME_NOT_UDP,
	RA_FRAME_FRAGMENT,
	RA_FRAME_TRUNCATED,
	RA_FRAME_MALFORMED,
};
/* linktype: a pcap DLT_* value. caplen bytes are present of a frame that
 * was wirelen long. */
enum ra_frame_verdict ra_frame_udp(int linktype, const uint8_t *frame, size_t caplen, size_t wirelen,
				   struct ra_udp_view *v);

/* Live Velodyne UDP (drivers/velodyne_udp.c): a non-blocking socket read
 * in recvmmsg batches, with kernel receive timestamps. */
struct ra_velo_udp_opts {
	const char *bind_addr;   /* NULL: every local address (receives the sensor's broadcast) */
	uint16_t port;           /* 0: an ephemeral port (tests); see ra_velo_udp_port */
	const char *source_addr; /* NULL: any sender; else only datagrams from this IPv4 address */
	int rcvbuf;              /* SO_RCVBUF bytes; 0: the system default */
};
int ra_velo_udp_open(struct ra_lidar_source *s, const struct ra_velo_udp_opts *o, char *err,
		     size_t errlen);
uint16_t ra_velo_udp_port(const struct ra_lidar_source *s); /* the bound port */
int ra_velo_udp_rcvbuf(const struct ra_lidar_source *s);    /* SO_RCVBUF as the kernel set it */

#endif
