/* Benchmark of the drivers layer (make bench): prints figures and writes
 * DIR/drivers.json.
 *
 *  1. decode throughput: cd_dbc_decode of the rig's four 32-byte messages,
 *     round robin (frames/s; median and p99 of 64-frame batches);
 *  2. device throughput: cd_devset_feed (decode + joints + F/T calibration);
 *  3. one tick of the rig's traffic: cd_bus_drain on four sockets (one per
 *     bus) + cd_devset_feed of the four frames + cd_devset_update.  This host
 *     has no CAN, so the sockets are AF_UNIX datagram socketpairs carrying
 *     struct canfd_frame-sized datagrams with SO_TIMESTAMPNS: the same
 *     recvmmsg + cmsg path, not the CAN stack's own receive cost. */
#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "drivers/can_bus.h"
#include "drivers/devices.h"
#include "tests/common/rig_devset.h"

static int64_t now_ns(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

static int cmp64(const void *a, const void *b)
{
	int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
	return x < y ? -1 : x > y;
}

static void pct(int64_t *v, size_t n, double *med, double *p99)
{
	qsort(v, n, sizeof *v, cmp64);
	*med = (double)v[n / 2];
	*p99 = (double)v[(size_t)(0.99 * (double)(n - 1))];
}


static void rig_frames(const cd_dbc *db, cd_frame fr[4])
{
	for (int k = 0; k < 4; k++) {
		memset(&fr[k], 0, sizeof fr[k]);
		fr[k].id = db->messages[k].id;
		fr[k].len = 32;
		fr[k].flags = CD_FRAME_FD | CD_FRAME_BRS;
		for (int b = 0; b < 32; b++)
			fr[k].data[b] = (uint8_t)(b * 13 + k);
		fr[k].data[5] = 0; /* joint positions inside the DBC range */
		fr[k].data[15] = 0;
		fr[k].data[25] = 0;
	}
}

int main(int argc, char **argv)
{
	const char *dir = argc > 1 ? argv[1] : "build/bench";
	cd_dbc db;
	cd_devset *ds;
	char err[256];
	if (cd_dbc_load(&db, "config/rig.dbc", err, sizeof err) || rig_devset(&db, NULL, &ds, err, sizeof err)) {
		fprintf(stderr, "bench_drivers: %s\n", err);
		return 1;
	}
	cd_frame fr[4];
	rig_frames(&db, fr);

	/* 1. decode */
	enum { BATCH = 64, NB = 20000 };
	static int64_t t_dec[NB], t_dev[NB];
	double vals[16];
	uint8_t st[16];
	volatile double sink = 0;
	for (int b = 0; b < NB; b++) {
		int64_t t0 = now_ns();
		for (int i = 0; i < BATCH; i++) {
			const cd_frame *f = &fr[i & 3];
			const cd_dbc_message *m = cd_dbc_find(&db, f->id, false);
			cd_dbc_decode(m, &db, f, vals, st, NULL);
			sink += vals[3];
		}
		t_dec[b] = now_ns() - t0;
	}
	/* 2. decode + devices */
	for (int b = 0; b < NB; b++) {
		int64_t t0 = now_ns();
		for (int i = 0; i < BATCH; i++) {
			fr[i & 3].data[0] = (uint8_t)(i >> 2); /* counters advance */
			fr[i & 3].t_ns = 1;
			cd_devset_feed(ds, &fr[i & 3]);
		}
		t_dev[b] = now_ns() - t0;
	}
	double dm, d99, vm, v99;
	pct(t_dec, NB, &dm, &d99);
	pct(t_dev, NB, &vm, &v99);
	dm /= BATCH, d99 /= BATCH, vm /= BATCH, v99 /= BATCH;

	/* 3. one tick: drain four sockets + feed + update */
	int sp[4][2];
	static cd_bus bus[4];
	for (int k = 0; k < 4; k++) {
		if (socketpair(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK, 0, sp[k]) < 0) {
			perror("socketpair");
			return 1;
		}
		int one = 1;
		setsockopt(sp[k][1], SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one);
		cd_bus_config c;
		memset(&c, 0, sizeof c);
		snprintf(c.ifname, sizeof c.ifname, "bench%d", k);
		c.fd = true;
		c.bus_index = (uint8_t)k;
		cd_bus_init(&bus[k], &c);
		bus[k].sock = sp[k][1]; /* stand-in for a bound CAN_RAW socket */
		bus[k].stats.state = CD_BUS_ERROR_ACTIVE;
	}
	/* The tick is what the RT loop pays: measure it as the loop runs it,
	 * under SCHED_FIFO when allowed (it is here as root), else say so. */
	struct sched_param sp_fifo = {.sched_priority = 50};
	bool fifo = sched_setscheduler(0, SCHED_FIFO, &sp_fifo) == 0;
	enum { TICKS = 20000 };
	static int64_t t_tick[TICKS];
	uint8_t wire[72];
	cd_frame in[16];
	long frames = 0;
	for (int t = 0; t < TICKS; t++) {
		for (int k = 0; k < 4; k++) {
			/* struct canfd_frame: id (4), len, flags, res0, res1, data[64] */
			memset(wire, 0, sizeof wire);
			uint32_t id = fr[k].id;
			memcpy(wire, &id, 4);
			wire[4] = 32;
			wire[5] = 1;
			memcpy(wire + 8, fr[k].data, 32);
			wire[8] = (uint8_t)t;
			if (send(sp[k][0], wire, sizeof wire, 0) != (ssize_t)sizeof wire) {
				perror("send");
				return 1;
			}
		}
		int64_t t0 = now_ns();
		for (int k = 0; k < 4; k++) {
			int n = cd_bus_drain(&bus[k], in, 16);
			for (int i = 0; i < n; i++)
				cd_devset_feed(ds, &in[i]);
			frames += n;
		}
		cd_devset_update(ds, in[0].t_ns);
		t_tick[t] = now_ns() - t0;
	}
	if (fifo) {
		struct sched_param sp_other = {.sched_priority = 0};
		sched_setscheduler(0, SCHED_OTHER, &sp_other);
	}
	double tm, t99;
	pct(t_tick, TICKS, &tm, &t99);
	cd_devset_stats dst;
	cd_devset_stats_get(ds, &dst);

	printf("drivers: decode (cd_dbc_decode, rig 32-byte frames): median %.1f ns/frame (%.2f Mframes/s), p99 %.1f ns\n",
	       dm, 1e3 / dm, d99);
	printf("drivers: decode + devices (cd_devset_feed): median %.1f ns/frame (%.2f Mframes/s), p99 %.1f ns\n",
	       vm, 1e3 / vm, v99);
	printf("drivers: one rig tick (drain 4 sockets + feed 4 frames + update), AF_UNIX stand-in, %s: "
	       "median %.2f us, p99 %.2f us = %.2f %% / %.2f %% of the 125 us period (%ld frames, %llu used)\n",
	       fifo ? "SCHED_FIFO 50" : "SCHED_OTHER (FIFO refused)", tm / 1e3, t99 / 1e3, tm / 1250.0,
	       t99 / 1250.0, frames, (unsigned long long)dst.used);
	char path[512];
	snprintf(path, sizeof path, "%s/drivers.json", dir);
	FILE *o = fopen(path, "w");
	if (!o) {
		fprintf(stderr, "bench_drivers: %s: %s\n", path, strerror(errno));
		return 1;
	}
	fprintf(o,
	        "{\"decode_ns_per_frame\":{\"median\":%.2f,\"p99\":%.2f},\"decode_frames_per_s\":%.0f,\n"
	        " \"devset_feed_ns_per_frame\":{\"median\":%.2f,\"p99\":%.2f},\"devset_frames_per_s\":%.0f,\n"
	        " \"tick_drain_decode_us\":{\"median\":%.3f,\"p99\":%.3f},\"tick_fraction_of_125us\":{\"median\":%.5f,\"p99\":%.5f},\n"
	        " \"tick_transport\":\"AF_UNIX datagram socketpair stand-in (no CAN on this host)\",\"ticks\":%d,\n"
	        " \"tick_sched\":\"%s\"}\n",
	        dm, d99, 1e9 / dm, vm, v99, 1e9 / vm, tm / 1e3, t99 / 1e3, tm / 125000.0, t99 / 125000.0, TICKS,
	        fifo ? "SCHED_FIFO 50" : "SCHED_OTHER");
	fclose(o);
	for (int k = 0; k < 4; k++) {
		close(sp[k][0]);
		cd_bus_close(&bus[k]);
	}
	cd_devset_free(ds);
	cd_dbc_free(&db);
	(void)sink;
	return 0;
}
