/* SPDX-License-Identifier: Apache-2.0 */
/* Velodyne decode throughput on one core: the monterey capture's 2702
 * HDL-32E data packets decoded from memory (packets/s, points/s, and the
 * allocations our code makes while doing it, counted through the linker's
 * --wrap) against a plain reference decoder in this file, then the same
 * packets read from a pcap file by our replay and by PCL's HDLGrabber, with
 * the points of every revolution compared.
 *
 * --count N [ours|ref]: decode the packets N times and nothing else, for an
 * instruction count (valgrind --tool=callgrind, qemu's -plugin insn). */
#include "radalign/lidar_source.h"
#include "radalign/velodyne.h"

#include <errno.h>
#include <math.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define CAPTURE "tests/data/velodyne/monterey-first-100-packets.pcap"
#define MAX_PKTS 3000
#define MAX_REVS 64
#define BATCHES 15
#define PASSES 20
#define COPIES 10 /* of the capture in the file both replays read */

/* allocations by our code: -Wl,--wrap=malloc,calloc,realloc */
static volatile unsigned long allocs;
void *__real_malloc(size_t);
void *__real_calloc(size_t, size_t);
void *__real_realloc(void *, size_t);
void *__wrap_malloc(size_t n) { allocs++; return __real_malloc(n); }
void *__wrap_calloc(size_t a, size_t b) { allocs++; return __real_calloc(a, b); }
void *__wrap_realloc(void *p, size_t n) { allocs++; return __real_realloc(p, n); }

#ifdef HAVE_PCL
int bench_pcl_hdl(const char *pcap, unsigned long packets, double *seconds, unsigned long *sweep_sizes,
		  unsigned max_sweeps, unsigned *n_sweeps, char *err, size_t errlen);
#endif

static uint8_t pkt[MAX_PKTS][RA_VELO_PACKET_LEN];
static uint8_t frame_hdr[MAX_PKTS][42];
static int npkts;
static struct ra_velo_decoder dec;
static struct ra_velo_point pts[RA_VELO_MAX_POINTS];

/* The reference: the plainest HDL-32E decoder that gives every point its
 * place, written here for the comparison. It keeps what most open decoders
 * emit (x, y, z, intensity, ring and the firing time, as float) and drops
 * what ours adds: no calibration beyond the built-in elevations, no auto
 * model, no azimuth or distance per point, no revolution marks. The laser's
 * azimuth is interpolated as ours does (whole 0.01°, rounded), its cos/sin
 * read from a float table. */
struct ref_point {
	float x, y, z, intensity;
	uint16_t ring;
	float time_us; /* after the packet's timestamp */
};

static float ref_cos[RA_VELO_AZIMUTH_UNITS], ref_sin[RA_VELO_AZIMUTH_UNITS];
static float ref_cv[32], ref_sv[32];
static struct ref_point ref_pts[RA_VELO_MAX_POINTS];

static void ref_init(void)
{
	for (int i = 0; i < RA_VELO_AZIMUTH_UNITS; i++) {
		ref_cos[i] = (float)cos(i * M_PI / 18000);
		ref_sin[i] = (float)sin(i * M_PI / 18000);
	}
	for (unsigned k = 0; k < 32; k++) {
		double e = ra_velo_elevation_deg(RA_VELO_HDL32E, k) * M_PI / 180;
		ref_cv[k] = (float)cos(e);
		ref_sv[k] = (float)sin(e);
	}
}

__attribute__((noinline)) static int ref_decode(const uint8_t *b, size_t len, struct ref_point *out)
{
	if (len != RA_VELO_PACKET_LEN)
		return -1;
	int n = 0;
	for (int i = 0; i < RA_VELO_BLOCKS; i++) {
		const uint8_t *blk = b + 100 * i;
		if (blk[0] != 0xff || blk[1] != 0xee)
			return -1;
		/* the step to the next block; the last block's from the one before */
		const uint8_t *lo = i < 11 ? blk : blk - 100;
		unsigned az = blk[2] | blk[3] << 8;
		unsigned step = ((unsigned)(lo[102] | lo[103] << 8) + 36000 - (unsigned)(lo[2] | lo[3] << 8)) % 36000;
		for (unsigned k = 0; k < 32; k++) {
			const uint8_t *c = blk + 4 + 3 * k;
			unsigned raw = c[0] | c[1] << 8;
			if (!raw)
				continue;
			unsigned a = az + (step * k + 20) / 40;
			if (a >= 36000)
				a -= 36000;
			float r = raw * 0.002f, xy = r * ref_cv[k];
			struct ref_point *p = &out[n++];
			p->x = xy * ref_sin[a];
			p->y = xy * ref_cos[a];
			p->z = r * ref_sv[k];
			p->intensity = c[2];
			p->ring = (uint16_t)k;
			p->time_us = i * 46.08f + k * 1.152f;
		}
	}
	return n;
}

static double now_s(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return t.tv_sec + t.tv_nsec * 1e-9;
}

static double cpu_s(void)
{
	struct timespec t;
	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
	return t.tv_sec + t.tv_nsec * 1e-9;
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

static double median(double *v, int n)
{
	qsort(v, (size_t)n, sizeof *v, cmp_double);
	return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Points per revolution as our decoder splits them; returns revolutions seen. */
static int count_revs(struct ra_velo_decoder *d, const uint8_t *b, unsigned long *revs, int *cur)
{
	struct ra_velo_packet_info info;
	int n = ra_velo_decode(d, b, RA_VELO_PACKET_LEN, pts, RA_VELO_MAX_POINTS, &info);
	if (n < 0)
		return n;
	for (int k = 0; k < RA_VELO_BLOCKS; k++) {
		if (info.new_revolution >> k & 1 && *cur < MAX_REVS - 1)
			(*cur)++;
		revs[*cur] += (unsigned long)(info.block_start[k + 1] - info.block_start[k]);
	}
	return n;
}

static int load(void)
{
	static struct ra_lidar_packet p;
	struct ra_lidar_source s;
	struct ra_pcap_opts o = {0};
	char err[256];
	if (ra_pcap_open(&s, CAPTURE, &o, err, sizeof err)) {
		fprintf(stderr, "bench_velodyne: %s\n", err);
		return -1;
	}
	while (npkts < MAX_PKTS && s.ops->read(&s, &p) == 0)
		if (p.len == RA_VELO_PACKET_LEN)
			memcpy(pkt[npkts++], p.data, RA_VELO_PACKET_LEN);
	s.ops->close(&s);
	/* the frame headers, to write the capture again (all the same: broadcast from the sensor) */
	FILE *f = fopen(CAPTURE, "rb");
	uint8_t rec[16 + 1248];
	int k = 0;
	if (!f || fseek(f, 24, SEEK_SET))
		return -1;
	while (k < npkts && fread(rec, 1, 16, f) == 16) {
		uint32_t cap;
		memcpy(&cap, rec + 8, 4);
		if (cap > sizeof rec - 16 || fread(rec + 16, 1, cap, f) != cap)
			break;
		if (cap == 42 + RA_VELO_PACKET_LEN)
			memcpy(frame_hdr[k++], rec + 16, 42);
	}
	fclose(f);
	return k == npkts ? 0 : -1;
}

/* The data packets COPIES times, every record at one timestamp. */
static int write_capture(const char *path, int copies)
{
	FILE *f = fopen(path, "wb");
	if (!f)
		return -errno;
	uint32_t gh[6] = {0xa1b2c3d4, 2 | 4u << 16, 0, 0, 65535, 1};
	fwrite(gh, 4, 6, f);
	for (int c = 0; c < copies; c++) {
		for (int i = 0; i < npkts; i++) {
			uint32_t rh[4] = {1355263592, 0, 42 + RA_VELO_PACKET_LEN, 42 + RA_VELO_PACKET_LEN};
			fwrite(rh, 4, 4, f);
			fwrite(frame_hdr[i], 1, 42, f);
			fwrite(pkt[i], 1, RA_VELO_PACKET_LEN, f);
		}
	}
	return fclose(f) ? -errno : 0;
}

/* Our replay of the file: open, read every record, decode every payload. */
static double our_pcap_run(const char *path, unsigned long *packets)
{
	static struct ra_lidar_packet p;
	struct ra_lidar_source s;
	struct ra_pcap_opts o = {0};
	char err[256];
	double t0 = now_s();
	if (ra_pcap_open(&s, path, &o, err, sizeof err))
		return -1;
	ra_velo_decoder_init(&dec, RA_VELO_MODEL_AUTO);
	struct ra_velo_packet_info info;
	*packets = 0;
	while (s.ops->read(&s, &p) == 0)
		*packets += ra_velo_decode(&dec, p.data, p.len, pts, RA_VELO_MAX_POINTS, &info) >= 0;
	s.ops->close(&s);
	return now_s() - t0;
}

/* --count N [ours|ref]: only the decoding, for an instruction count */
static int count_only(int passes, const char *which)
{
	struct ra_velo_packet_info info;
	unsigned long sink = 0;
	int ours = strcmp(which, "ref") != 0;
	ref_init();
	ra_velo_decoder_init(&dec, RA_VELO_MODEL_AUTO);
	for (int p = 0; p < passes; p++)
		for (int i = 0; i < npkts; i++)
			sink += (unsigned long)(ours ? ra_velo_decode(&dec, pkt[i], RA_VELO_PACKET_LEN, pts, RA_VELO_MAX_POINTS,
								      &info)
						     : ref_decode(pkt[i], RA_VELO_PACKET_LEN, ref_pts));
	printf("%s: %d packets x %d passes decoded, %lu points\n", ours ? "ours" : "ref", npkts, passes, sink);
	return 0;
}

int main(int argc, char **argv)
{
	cpu_set_t one;
	CPU_ZERO(&one);
	CPU_SET(sched_getcpu(), &one);
	sched_setaffinity(0, sizeof one, &one); /* one core for our side */
	if (load()) {
		fprintf(stderr, "bench_velodyne: cannot read %s (run from the repository root)\n", CAPTURE);
		return 1;
	}
	if (argc >= 3 && !strcmp(argv[1], "--count"))
		return count_only(atoi(argv[2]), argc >= 4 ? argv[3] : "ours");

	/* allocations while decoding: the counter itself is checked first */
	unsigned long before = allocs;
	void *volatile probe = malloc(8);
	free(probe);
	int wrapped = allocs == before + 1;
	ra_velo_decoder_init(&dec, RA_VELO_MODEL_AUTO);
	unsigned long ours[MAX_REVS] = {0}, points = 0;
	int cur = 0;
	before = allocs;
	for (int i = 0; i < npkts; i++)
		points += (unsigned long)count_revs(&dec, pkt[i], ours, &cur);
	unsigned long decode_allocs = allocs - before;
	int our_revs = cur + 1;

	/* the reference gives the same points: to float rounding, and 0.01° where
	 * an interpolation tie rounds up there and to even in ours (< 2 cm at 100 m) */
	ref_init();
	double ref_worst = 0;
	long ref_n = 0, our_n = 0;
	ra_velo_decoder_init(&dec, RA_VELO_MODEL_AUTO);
	for (int i = 0; i < npkts; i++) {
		struct ra_velo_packet_info info;
		int a = ra_velo_decode(&dec, pkt[i], RA_VELO_PACKET_LEN, pts, RA_VELO_MAX_POINTS, &info);
		int b = ref_decode(pkt[i], RA_VELO_PACKET_LEN, ref_pts);
		our_n += a, ref_n += b;
		for (int k = 0; k < a && a == b; k++)
			ref_worst = fmax(ref_worst, fmax(fabs(pts[k].x - ref_pts[k].x),
							 fmax(fabs(pts[k].y - ref_pts[k].y), fabs(pts[k].z - ref_pts[k].z))));
	}

	/* throughput in CPU time (the machine is shared): BATCHES batches of
	 * PASSES passes, ours and the reference in turn */
	double t[BATCHES], tr[BATCHES];
	struct ra_velo_packet_info info;
	volatile unsigned long sink = 0;
	for (int b = 0; b < BATCHES; b++) {
		ra_velo_decoder_init(&dec, RA_VELO_MODEL_AUTO);
		double t0 = cpu_s();
		for (int p = 0; p < PASSES; p++)
			for (int i = 0; i < npkts; i++)
				sink += (unsigned long)ra_velo_decode(&dec, pkt[i], RA_VELO_PACKET_LEN, pts,
								      RA_VELO_MAX_POINTS, &info);
		t[b] = cpu_s() - t0;
		t0 = cpu_s();
		for (int p = 0; p < PASSES; p++)
			for (int i = 0; i < npkts; i++)
				sink += (unsigned long)ref_decode(pkt[i], RA_VELO_PACKET_LEN, ref_pts);
		tr[b] = cpu_s() - t0;
	}
	double best = t[0], rbest = tr[0];
	for (int b = 1; b < BATCHES; b++)
		best = fmin(best, t[b]), rbest = fmin(rbest, tr[b]);
	double tb = median(t, BATCHES), rb = median(tr, BATCHES);
	double pps = npkts * (double)PASSES / tb, ptps = points * (double)PASSES / tb;
	printf("Velodyne decode, %s: %d HDL-32E data packets, %lu points, %d revolutions\n", CAPTURE, npkts, points,
	       our_revs);
	printf("  in memory, one core:   %10.0f packets/s  %12.0f points/s  (%.2f us/packet; CPU time, median of %d x %d "
	       "passes; best %.2f us)\n",
	       pps, ptps, 1e6 / pps, BATCHES, PASSES, 1e6 * best / (npkts * (double)PASSES));
	printf("  plain reference decoder (xyz, intensity, ring, time): %10.0f packets/s (%.2f us/packet; best %.2f us); "
	       "same points: %s (%ld, %ld; xyz within %.2g m)\n",
	       npkts * (double)PASSES / rb, 1e6 * rb / (npkts * (double)PASSES), 1e6 * rbest / (npkts * (double)PASSES),
	       ref_n == our_n && ref_worst < 0.02 ? "yes" : "NO", our_n, ref_n, ref_worst);
	printf("  ratio ours / reference speed: %.2f x median, %.2f x best (target >= 0.8 x: %s)\n", rb / tb,
	       rbest / best, rb / tb >= 0.8 ? "met" : "NOT met");
	printf("  allocations while decoding %d packets: %lu%s\n", npkts, decode_allocs,
	       wrapped ? "" : " (the allocator wrapper is not active: not counted)");
	printf("  target >= 100000 packets/s: %s\n", pps >= 1e5 ? "met" : "NOT met");

	char path[] = "/tmp/bench-velodyne-XXXXXX";
	int fd = mkstemp(path);
	if (fd < 0 || write_capture(path, COPIES)) {
		fprintf(stderr, "bench_velodyne: cannot write %s\n", path);
		return 1;
	}
	close(fd);
	double ot[5];
	unsigned long op = 0;
	for (int r = 0; r < 5; r++)
		ot[r] = our_pcap_run(path, &op);
	double our_file = median(ot, 5);
	printf("  pcap file (%d copies, one timestamp), our replay + decoder, one core: %.3f s, %.0f packets/s\n",
	       COPIES, our_file, op / our_file);
#ifdef HAVE_PCL
	double pt[3];
	unsigned long sizes[MAX_REVS * COPIES];
	unsigned n_sweeps = 0;
	char err[256] = "";
	int ok = 1;
	for (int r = 0; r < 3 && ok; r++)
		ok = bench_pcl_hdl(path, (unsigned long)npkts * COPIES, &pt[r], sizes, MAX_REVS * COPIES, &n_sweeps, err,
				   sizeof err) == 0;
	if (!ok) {
		printf("  PCL HDLGrabber: failed: %s\n", err);
	} else {
		double pcl_file = median(pt, 3);
		printf("  same file, pcl::HDLGrabber (its reader and decoder threads):   %.3f s, %.0f packets/s\n",
		       pcl_file, npkts * (double)COPIES / pcl_file);
		printf("  ratio PCL time / ours: %.2f x (target >= 3 x: %s)\n", pcl_file / our_file,
		       pcl_file / our_file >= 3 ? "met" : "NOT met");
		/* points per revolution, one copy of the capture */
		write_capture(path, 1);
		bench_pcl_hdl(path, (unsigned long)npkts, &pt[0], sizes, MAX_REVS, &n_sweeps, err, sizeof err);
		int same = 0;
		for (unsigned i = 0; i < n_sweeps && (int)i < our_revs; i++)
			same += sizes[i] == ours[i];
		printf("  points per revolution, PCL sweeps vs ours: %d of %u sweeps equal (PCL fires no sweep for the "
		       "last, unfinished revolution; we have %d)\n",
		       same, n_sweeps, our_revs);
		for (unsigned i = 0; i < n_sweeps && (int)i < our_revs; i++)
			if (sizes[i] != ours[i])
				printf("    revolution %u: PCL %lu, ours %lu\n", i, sizes[i], ours[i]);
	}
#else
	printf("  PCL comparison not built: pkg-config found no pcl_io (apt-get install libpcl-dev)\n");
#endif
	unlink(path);
	return sink == 0; /* keeps the timed loop from being optimised away */
}
