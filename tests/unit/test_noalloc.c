/* Nothing allocates in steady state: the solvers and the radar codec. The
 * allocator is replaced in this program, so every call in the process is
 * counted, also those made inside shared libraries (PCL, libstdc++'s operator
 * new, libc): a -Wl,--wrap would only see the calls our own objects make.
 * Under AddressSanitizer, which owns the allocator, its allocation hook
 * counts instead. */
#include "harness.h"
#include "simcorr.h"

#include "radalign/bootstrap.h"
#include "radalign/calib.h"
#include "radalign/fim.h"
#include "radalign/misalign.h"
#include "radalign/radar.h"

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

	return t_finish();
}
