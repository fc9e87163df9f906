/* SPDX-License-Identifier: Apache-2.0 */
/* Nothing allocates in steady state: the solvers, the radar codec, the LiDAR
 * target finder (both modes), the ground plane module alone and the
 * streaming core's LiDAR path. The allocator is replaced in this program, so
 * every call in the process is counted, also those made inside shared
 * libraries (PCL, libstdc++'s operator new, libc): a -Wl,--wrap would only
 * see the calls our own objects make. Under AddressSanitizer, which owns the
 * allocator, its allocation hook counts instead. */
#include "harness.h"
#include "lidar_revs.h"
#include "simcorr.h"

#include "radalign/bootstrap.h"
#include "radalign/calib.h"
#include "radalign/core.h"
#include "radalign/fim.h"
#include "radalign/ground_plane.h"
#include "radalign/lidar_source.h"
#include "radalign/lidar_target.h"
#include "radalign/misalign.h"
#include "radalign/radar.h"
#include "radalign/two_step.h"
#include "sim/sim.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>


/* volatile: the compiler assumes malloc touches no globals of ours */
static volatile unsigned long allocs, alloc_bytes;

static void count(size_t n)
{
	__atomic_fetch_add(&allocs, 1, __ATOMIC_RELAXED);
	__atomic_fetch_add(&alloc_bytes, n, __ATOMIC_RELAXED);
}

#ifdef __SANITIZE_ADDRESS__
int __sanitizer_install_malloc_and_free_hooks(void (*m)(const volatile void *, size_t), void (*f)(const volatile void *));
static void on_malloc(const volatile void *p, size_t n)
{
	(void)p;
	count(n);
}
static void on_free(const volatile void *p) { (void)p; }
static void counting_start(void) { __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free); }
#else
/* glibc's own entry points, exported for allocators that wrap it */
void *__libc_malloc(size_t);
void *__libc_calloc(size_t, size_t);
void *__libc_realloc(void *, size_t);
void *__libc_memalign(size_t, size_t);
void __libc_free(void *);
void *malloc(size_t n) { count(n); return __libc_malloc(n); }
void *calloc(size_t a, size_t b) { count(a * b); return __libc_calloc(a, b); }
void *realloc(void *p, size_t n) { count(n); return __libc_realloc(p, n); }
void free(void *p) { __libc_free(p); }
void *memalign(size_t a, size_t n) { count(n); return __libc_memalign(a, n); }
void *aligned_alloc(size_t a, size_t n) { count(n); return __libc_memalign(a, n); }
int posix_memalign(void **r, size_t a, size_t n)
{
	count(n);
	void *p = __libc_memalign(a, n);
	if (!p)
		return ENOMEM;
	*r = p;
	return 0;
}
static void counting_start(void) {}
#endif

enum { N = 200, RUNS = 20 };
static struct ra_corr c[N];
static uint32_t mult[N], sel[N];
static double samples[RUNS * RA_BOOT_SAMPLE_LEN];

/* The LiDAR side on a short simulated session (target poses, then a drive):
 * every revolution through the finder in both modes, after a warm-up one. */
static const char scen[] = "{\"seed\": 5, \"people\": [{\"from_m\": [8, -5], \"to_m\": [8, 5]}],"
			   " \"session\": {\"heights\": 2, \"positions_per_height\": 2, \"height_min_m\": 0.6,"
			   " \"height_max_m\": 1.0, \"range_min_m\": 3, \"range_max_m\": 5, \"rest_s\": 1.0, \"move_s\": 0.5},"
			   " \"drive\": {\"duration_s\": 2}}";

struct lt_run {
	struct ra_lidar_target_ctx *finder;
	struct ra_target target;
	struct ra_ground_plane_ctx *gp;      /* the ground plane module alone */
	struct ra_lidar_target_opts opts[2]; /* target search, ground only */
	unsigned revs, found, ground, planes;
	unsigned long allocs[3], bytes[3], worst_bytes[3];
};

static void on_rev(const struct ra_lidar_pt *pts, size_t n, double t0, void *arg)
{
	(void)t0;
	struct lt_run *r = arg;
	struct ra_lidar_target_fix fix;
	for (int m = 0; m < 2; m++) {
		unsigned long a = allocs, b = alloc_bytes;
		int rc = ra_lidar_target_find(r->finder, pts, n, &r->target, &r->opts[m], &fix);
		a = allocs - a;
		b = alloc_bytes - b;
		CHECK(rc == 0, "find %d", rc);
		if (r->revs == 0)
			continue; /* the warm-up revolution may take what it needs */
		r->allocs[m] += a;
		r->bytes[m] += b;
		if (b > r->worst_bytes[m])
			r->worst_bytes[m] = b;
		r->found += m == 0 && fix.status == RA_LT_FOUND;
		r->ground += m == 1 && fix.ground_valid;
	}
	struct ra_ground_plane g;
	unsigned long a = allocs, b = alloc_bytes;
	int rc = ra_ground_plane_fit(r->gp, pts, n, NULL, &g);
	a = allocs - a;
	b = alloc_bytes - b;
	CHECK(rc == 0, "ground plane %d", rc);
	if (r->revs) {
		r->allocs[2] += a;
		r->bytes[2] += b;
		if (b > r->worst_bytes[2])
			r->worst_bytes[2] = b;
		r->planes += g.valid;
	}
	r->revs++;
}

static void lidar_checks(void)
{
	static struct ra_scenario s;
	char err[256], dir[] = "/tmp/radalign-test-noalloc.XXXXXX", path[300];
	ra_scenario_default(&s);
	CHECK(ra_scenario_from_json(scen, &s, err, sizeof err) == 0, "%s", err);
	CHECK(mkdtemp(dir) != NULL, "mkdtemp");
	CHECK(ra_simulate(&s, dir, NULL, NULL, err, sizeof err) == 0, "simulate: %s", err);
	char pcap[300];
	snprintf(pcap, sizeof pcap, "%s/lidar.pcap", dir);

	static struct lt_run r;
	CHECK(ra_lidar_target_ctx_new(LIDAR_REV_MAX, &r.finder) == 0, "the finder's context");
	CHECK(ra_ground_plane_ctx_new(LIDAR_REV_MAX, &r.gp) == 0, "the ground plane's context");
	r.target = s.target;
	ra_lidar_target_opts_default(&r.opts[0]);
	r.opts[1] = r.opts[0];
	r.opts[1].ground_only = 1;
	int revs = lidar_revs_from_pcap(pcap, on_rev, &r);
	printf("noalloc: LiDAR finder over %u revolutions after the warm-up (target found in %u, ground in %u): "
	       "target search %lu allocations, %lu bytes (worst revolution %lu); ground only %lu allocations, %lu bytes "
	       "(worst %lu)\n", r.revs ? r.revs - 1 : 0, r.found, r.ground, r.allocs[0], r.bytes[0], r.worst_bytes[0],
	       r.allocs[1], r.bytes[1], r.worst_bytes[1]);
	printf("noalloc: the ground plane module over the same revolutions (a plane in %u): %lu allocations, %lu bytes "
	       "(worst %lu)\n", r.planes, r.allocs[2], r.bytes[2], r.worst_bytes[2]);
	CHECK(revs >= 40, "revolutions %d", revs);
	CHECK(r.found >= 10 && r.ground >= (unsigned)revs - 2, "the session exercises the finder: %u found, %u ground",
	      r.found, r.ground);
	CHECK(r.allocs[0] == 0, "the target search allocated %lu times (%lu bytes) over %u revolutions", r.allocs[0],
	      r.bytes[0], r.revs - 1);
	CHECK(r.allocs[1] == 0, "the ground-only search allocated %lu times (%lu bytes) over %u revolutions", r.allocs[1],
	      r.bytes[1], r.revs - 1);
	CHECK(r.planes >= (unsigned)revs - 2, "the ground plane module found %u planes", r.planes);
	CHECK(r.allocs[2] == 0, "the ground plane module allocated %lu times (%lu bytes) over %u revolutions", r.allocs[2],
	      r.bytes[2], r.revs - 1);
	ra_lidar_target_ctx_free(r.finder);
	ra_ground_plane_ctx_free(r.gp);

	/* the same packets through the streaming core, as the daemon feeds it:
	 * target search for the first half, then the drive's ground only */
	static struct ra_core core;
	static struct ra_config cfg;
	static struct ra_lidar_packet pkt;
	struct ra_lidar_source src;
	struct ra_pcap_opts po = {.dst_port = 2368};
	ra_config_default(&cfg);
	CHECK(ra_core_init(&core, &cfg, ra_radar_layout_builtin(cfg.radar_layout), err, sizeof err) == 0, "core: %s", err);
	CHECK(ra_pcap_open(&src, pcap, &po, err, sizeof err) == 0, "%s", err);
	unsigned long core_allocs = 0, core_bytes = 0, counted = 0;
	while (src.ops->read(&src, &pkt) == 0) {
		core.ground_only = core.stats.revolutions >= (unsigned long)revs / 2;
		unsigned long a = allocs, b = alloc_bytes, warm = core.stats.revolutions >= 1;
		ra_core_lidar(&core, &pkt);
		if (warm) {
			core_allocs += allocs - a;
			core_bytes += alloc_bytes - b;
			counted++;
		}
	}
	src.ops->close(&src);
	printf("noalloc: the core over %lu packets (%lu revolutions, target found in %lu, %lu ground planes): "
	       "%lu allocations, %lu bytes\n", counted, core.stats.revolutions, core.stats.targets_found, core.n_ground,
	       core_allocs, core_bytes);
	CHECK(core.stats.revolutions >= (unsigned long)revs - 1 && core.stats.targets_found >= 5 && core.n_ground >= 40,
	      "the core saw %lu revolutions, %lu targets, %zu ground planes", core.stats.revolutions,
	      core.stats.targets_found, core.n_ground);
	CHECK(core_allocs == 0, "the core's LiDAR path allocated %lu times (%lu bytes)", core_allocs, core_bytes);
	ra_core_free(&core);

	snprintf(path, sizeof path, "rm -rf %s", dir);
	if (system(path))
		fprintf(stderr, "could not remove %s\n", dir);
}

int main(void)
{
	struct sim_opts so;
	struct ra_rng rng;
	sim_default(&so);
	so.range_sigma = 0.02;
	so.az_sigma_deg = 0.3;
	so.rcs_sigma = 0.5;
	so.set_variances = true;
	ra_rng_seed(&rng, 3);
	sim_generate(&so, &rng, c, N);

	counting_start();
	/* the counter works: our own call is seen, and one made inside libc */
	unsigned long before = allocs;
	void *volatile p = malloc(16);
	free(p);
	CHECK(allocs == before + 1, "the counter sees our malloc (%lu)", allocs - before);
	before = allocs;
	char *volatile d = strdup("inside a shared library");
	free(d);
	CHECK(allocs == before + 1, "the counter sees libc's (%lu)", allocs - before);

	struct ra_calib_options o;
	struct ra_step_result s1, s2, b;
	struct ra_fim f;
	struct ra_fim_options fo;
	struct ra_bootstrap_result br;
	static struct ra_two_step_result ts;
	struct ra_misalign m;
	double full[RA_NFULL] = {0}, init[RA_NCALIB] = {0}, n[3] = {0.01, 0.02, 1}, cov6[36] = {0};
	ra_calib_options_default(&o);
	ra_fim_options_default(&fo);
	fo.sigma = 0.02;

	before = allocs;
	for (int w = 0; w < 2; w++) {
		o.weighted = w;
		o.range_offset = w;
		CHECK(ra_step1_solve(c, N, NULL, &o, init, &s1) == 0, "step 1");
		CHECK(ra_step2_solve(c, N, NULL, &o, &s1, &s2) == 0, "step 2");
		CHECK(ra_bootstrap(c, N, &o, &s1, &s2, RUNS, 1, mult, samples, &br) == 0, "bootstrap");
		CHECK(ra_baseline_2d(c, N, &o, init, &b) == 0, "2d");
		CHECK(ra_baseline_man(c, N, 16.0, &o, init, sel, &b) == 0, "man");
		struct ra_two_step_opts to;
		ra_two_step_opts_default(&to);
		to.calib = o;
		CHECK(ra_two_step(c, N, &to, &ts) == 0, "two-step");
	}
	memcpy(full, s2.calib, sizeof(double) * RA_NCALIB);
	full[RA_FULL_C0] = s2.curve[0];
	full[RA_FULL_C2] = s2.curve[1];
	CHECK(ra_fim_compute(c, N, NULL, full, &fo, &f) == 0, "fim 1");
	fo.step = 2;
	CHECK(ra_fim_compute(c, N, NULL, full, &fo, &f) == 0, "fim 2");
	char msg[256];
	ra_ident_verdict(&f, c, N, full, NULL, msg, sizeof msg);
	for (int k = 0; k < 6; k++)
		cov6[k * 7] = 1e-6;
	CHECK(ra_misalign_compute(n, NULL, full, cov6, &m) == 0, "misalign");
	CHECK(allocs == before, "the solvers allocated %lu times", allocs - before);

	/* the radar decoder and encoder: nothing per frame either */
	static struct ra_radar_decoder dec;
	static struct ra_radar_codec codec;
	static struct ra_radar_cycle cyc, out;
	static struct ra_can_frame frames[300];
	char err[128];
	before = allocs;
	for (unsigned k = 0; ra_radar_layout_builtin_name(k); k++) {
		const struct ra_radar_layout *l = ra_radar_layout_builtin(ra_radar_layout_builtin_name(k));
		CHECK(ra_radar_codec_init(&codec, l, 0, err, sizeof err) == 0, "%s", err);
		CHECK(ra_radar_decoder_init(&dec, l, 0, err, sizeof err) == 0, "%s", err);
		memset(&cyc, 0, sizeof cyc);
		cyc.n = 10;
		for (unsigned i = 0; i < cyc.n; i++) {
			cyc.det[i].key = i;
			cyc.det[i].v[RA_F_RANGE] = 4 + i;
			cyc.det[i].v[RA_F_RCS] = 12;
			cyc.det[i].v[RA_F_STATUS] = cyc.det[i].v[RA_F_QUALITY] = 1;
			cyc.det[i].has = (1u << RA_F_RANGE) | (1u << RA_F_AZIMUTH) | (1u << RA_F_RCS) | (1u << RA_F_STATUS) |
					 (1u << RA_F_QUALITY);
		}
		int nf = ra_radar_encode(&codec, &cyc, frames, 300);
		CHECK(nf > 0, "encode %d", nf);
		int got = 0;
		for (int i = 0; i < nf; i++)
			got += ra_radar_decode(&dec, &frames[i], &out) == 1;
		got += ra_radar_flush(&dec, &out);
		CHECK(got == 1 && out.n == 10, "decoded %d cycles, %u detections", got, out.n);
	}
	CHECK(allocs == before, "the radar codec allocated %lu times", allocs - before);

	lidar_checks();
	return t_finish();
}
