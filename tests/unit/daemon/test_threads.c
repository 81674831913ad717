/* The daemon's threads together, as main.c runs them: the real-time loop
 * (cdd_loop_run_live at its own rate, fed the rig's synthesized traffic) and
 * the LCM thread (cdd_pub_consume publishing into an in-process LCM, memq://)
 * while a third thread subscribes. Every residual_t and contacts_t the
 * publisher says it sent arrives, and none is counted twice. `make
 * check-sanitize` runs this suite under ThreadSanitizer, which fails it on
 * any data race between the threads. */
#include <inttypes.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/lcm.h>

#include "daemon/config.h"
#include "daemon/loop.h"
#include "daemon/publish.h"
#include "lcmtypes/contactd_contacts_t.h"
#include "lcmtypes/contactd_residual_t.h"
#include "suites.h"
#include "synth.h"

static atomic_int stop_pub, stop_sub;
static atomic_uint_fast64_t got_residuals, got_contacts;

static void on_residual(const lcm_recv_buf_t *rb, const char *ch, const contactd_residual_t *m, void *u)
{
	(void)rb, (void)ch, (void)m, (void)u;
	atomic_fetch_add(&got_residuals, 1);
}

static void on_contacts(const lcm_recv_buf_t *rb, const char *ch, const contactd_contacts_t *m, void *u)
{
	(void)rb, (void)ch, (void)m, (void)u;
	atomic_fetch_add(&got_contacts, 1);
}

typedef struct {
	cdd_loop *L;
	cdd_pub *P;
	lcm_t *lcm;
	int64_t ticks;
} threads_arg;

static void *loop_thread(void *p)
{
	threads_arg *a = p;
	cdd_loop_run_live(a->L, a->ticks);
	return NULL;
}

static void *pub_thread(void *p)
{
	threads_arg *a = p;
	while (!atomic_load(&stop_pub))
		if (cdd_pub_consume(a->P) == 0) {
			struct timespec ts = { 0, 100000 };
			nanosleep(&ts, NULL);
		}
	while (cdd_pub_consume(a->P) > 0)
		;
	return NULL;
}

static void *sub_thread(void *p)
{
	threads_arg *a = p;
	while (!atomic_load(&stop_sub))
		lcm_handle_timeout(a->lcm, 10);
	return NULL;
}

START_TEST(t_loop_and_lcm_threads)
{
	static cdd_config cfg;
	static cdd_loop L;
	static cdd_pub P;
	char err[1024];
	cd_model *model = NULL;
	ck_assert_msg(cdd_config_load("config/rig.yaml", &cfg, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(cd_model_load("config/rig.yaml", &model, err, sizeof err) == 0, "%s", err);
	/* A quarter of a second at the loop's rate; the traffic starts when the
	 * loop does, on the clock the loop ages samples with. */
	const int64_t ticks = (int64_t)(0.25 * cd_model_rate_hz(model));
	struct timespec now;
	clock_gettime(CLOCK_MONOTONIC, &now);
	synth_opts so = synth_defaults((int)(ticks + ticks / 2 + 800));
	so.t0_ns = (int64_t)now.tv_sec * 1000000000 + now.tv_nsec + 20000000;
	cd_frame *frames;
	size_t nframes;
	ck_assert_msg(synth_frames(&so, &frames, &nframes, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(cdd_loop_init(&L, &cfg, model, false, err, sizeof err) == 0, "%s", err);
	L.log = frames;
	L.nlog = nframes;
	L.logend = nframes;
	lcm_t *lcm = lcm_create("memq://");
	ck_assert_ptr_nonnull(lcm);
	ck_assert_int_eq(cdd_pub_init(&P, &L, lcm, NULL, NULL), 0);
	contactd_residual_t_subscribe(lcm, cfg.lcm.ch_residual, on_residual, NULL);
	contactd_contacts_t_subscribe(lcm, cfg.lcm.ch_contacts, on_contacts, NULL);

	threads_arg a = { &L, &P, lcm, ticks };
	pthread_t tl, tp, ts;
	ck_assert_int_eq(pthread_create(&ts, NULL, sub_thread, &a), 0);
	ck_assert_int_eq(pthread_create(&tp, NULL, pub_thread, &a), 0);
	ck_assert_int_eq(pthread_create(&tl, NULL, loop_thread, &a), 0);
	pthread_join(tl, NULL);
	atomic_store(&stop_pub, 1);
	pthread_join(tp, NULL);
	/* What is queued in memq is handed out by the subscriber's next calls. */
	for (int k = 0; k < 200 && (atomic_load(&got_residuals) < P.residuals_sent ||
	                            atomic_load(&got_contacts) < P.contacts_sent); k++) {
		struct timespec w = { 0, 10000000 };
		nanosleep(&w, NULL);
	}
	atomic_store(&stop_sub, 1);
	pthread_join(ts, NULL);

	ck_assert_int_gt(L.tick, 0);
	ck_assert_uint_gt(P.records, 0);
	ck_assert_uint_gt(P.residuals_sent, 0);
	ck_assert_uint_eq(P.publish_errors, 0);
	ck_assert_uint_eq(atomic_load(&got_residuals), P.residuals_sent);
	ck_assert_uint_eq(atomic_load(&got_contacts), P.contacts_sent);
	cdd_pub_free(&P);
	cdd_loop_free(&L);
	lcm_destroy(lcm);
	cd_model_free(model);
}
END_TEST

Suite *suite_threads(void)
{
	Suite *s = suite_create("threads");
	TCase *tc = tcase_create("threads");
	tcase_set_timeout(tc, 120);
	tcase_add_test(tc, t_loop_and_lcm_threads);
	suite_add_tcase(s, tc);
	return s;
}
