/* make paper's path through the daemon: see daemon_path.h. */
#include "tests/paper/daemon_path.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "daemon/config.h"
#include "daemon/loop.h"

struct cdp {
	cdd_config cfg;
	cd_model *model;
	cdd_loop L;
};

int cdp_open(cdp **out, const char *rig_yaml, char *err, size_t errlen)
{
	cdp *P = calloc(1, sizeof *P);
	if (!P)
		return -ENOMEM;
	int rc = cdd_config_load(rig_yaml, &P->cfg, err, errlen);
	if (!rc)
		rc = cd_model_load(rig_yaml, &P->model, err, errlen);
	if (!rc) {
		P->cfg.rt.ring_capacity = CDD_REPLAY_RING;   /* drained after every tick */
		rc = cdd_loop_init(&P->L, &P->cfg, P->model, false, err, errlen);
	}
	if (rc) {
		cd_model_free(P->model);
		free(P);
		return rc;
	}
	*out = P;
	return 0;
}

double cdp_rate_hz(const cdp *P)
{
	return P->L.rate_hz;
}

const cd_output *cdp_tick(cdp *P, const cd_frame *f, size_t n, int64_t t_ns, size_t *taken, int *state)
{
	cdd_loop_set_frames(&P->L, f, n);
	cdd_loop_tick(&P->L, t_ns, t_ns);
	*taken = cdd_loop_frames_taken(&P->L);
	/* Consumed as the LCM thread would: nothing piles up. */
	while (cdd_ring_peek(&P->L.ring))
		cdd_ring_release(&P->L.ring);
	while (cdd_ring_peek(&P->L.ev))
		cdd_ring_release(&P->L.ev);
	while (cdd_ring_peek(&P->L.tare))
		cdd_ring_release(&P->L.tare);
	*state = P->L.health.state;
	bool stepped = P->L.health.state == CDD_STATE_RUNNING || P->L.health.state == CDD_STATE_DEGRADED;
	return stepped ? P->L.out : NULL;
}

cd_ws *cdp_ws(cdp *P)
{
	return P->L.ws;
}

const cd_model *cdp_model(const cdp *P)
{
	return P->model;
}

void cdp_close(cdp *P)
{
	if (!P)
		return;
	cdd_loop_free(&P->L);
	cd_model_free(P->model);
	free(P);
}
