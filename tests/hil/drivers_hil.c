/* HIL helper for the drivers tests (runs inside the CAN-capable kernel).
 *
 *   drivers_hil rx IFACE [--n N] [--ms T] [--fd] [--all] [--id HEX]... [--rcvbuf B] [--slow-us U] [--quiet]
 *       drain with cd_bus until N frames arrived (or T ms passed); print each
 *       frame as a candump line, then "stats rx=.. drops=.. ..." on stdout
 *   drivers_hil rig [--n N] [--ms T] [--calib FILE]
 *       the reference rig on vcan0..vcan3 through cd_bus + cd_devset
 *       (calibration from FILE, else identity): one line per frame with the SI
 *       values of every device in it (F/T: gauges G and wrench W)
 *   drivers_hil recover IFACE [--ms T] [--fd]
 *       drain, service and transmit every millisecond until a frame with id
 *       7EF arrives (or T ms passed), printing bus
 *       state changes and received frames; ends with a stats line
 *   drivers_hil parse [LOG]
 *       candump log -> cd_candump_parse -> cd_candump_format (normal form)
 * "ready" goes to stderr once the sockets are open. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "drivers/can_bus.h"
#include "drivers/candump.h"
#include "drivers/devices.h"
#include "tests/common/rig_devset.h"

static int64_t mono(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

static void print_stats(const cd_bus *b)
{
	const cd_bus_stats *s = &b->stats;
	printf("stats iface=%s rx=%llu drops=%llu bad=%llu tx=%llu unsent=%llu enobufs=%llu err=%llu "
	       "down=%llu reopens=%llu busoff=%llu passive=%llu warning=%llu restarted=%llu tec=%u rec=%u state=%s\n",
	       b->cfg.ifname, (unsigned long long)s->rx_frames, (unsigned long long)s->rx_drops,
	       (unsigned long long)s->rx_bad, (unsigned long long)s->tx_frames,
	       (unsigned long long)s->tx_unsent, (unsigned long long)s->tx_enobufs,
	       (unsigned long long)s->err_frames, (unsigned long long)s->down_events,
	       (unsigned long long)s->reopens, (unsigned long long)s->err_bus_off,
	       (unsigned long long)s->err_passive, (unsigned long long)s->err_warning,
	       (unsigned long long)s->err_restarted, s->tx_err_counter, s->rx_err_counter,
	       cd_bus_state_name(s->state));
}

static int cmd_rx(int argc, char **argv)
{
	cd_bus_config c;
	memset(&c, 0, sizeof c);
	long n = 1, ms = 5000, slow_us = 0;
	bool quiet = false;
	if (argc < 1)
		return 2;
	snprintf(c.ifname, sizeof c.ifname, "%s", argv[0]);
	c.error_frames = true;
	for (int a = 1; a < argc; a++) {
		if (!strcmp(argv[a], "--n") && a + 1 < argc)
			n = atol(argv[++a]);
		else if (!strcmp(argv[a], "--ms") && a + 1 < argc)
			ms = atol(argv[++a]);
		else if (!strcmp(argv[a], "--fd"))
			c.fd = true;
		else if (!strcmp(argv[a], "--all"))
			c.accept_all = true;
		else if (!strcmp(argv[a], "--quiet"))
			quiet = true;
		else if (!strcmp(argv[a], "--rcvbuf") && a + 1 < argc)
			c.rcvbuf_bytes = atoi(argv[++a]);
		else if (!strcmp(argv[a], "--slow-us") && a + 1 < argc)
			slow_us = atol(argv[++a]);
		else if (!strcmp(argv[a], "--id") && a + 1 < argc && c.n_ids < CD_BUS_MAX_IDS) {
			const char *h = argv[++a];
			c.ids_ext[c.n_ids] = strlen(h) == 8;
			c.ids[c.n_ids++] = (uint32_t)strtoul(h, NULL, 16);
		} else {
			fprintf(stderr, "drivers_hil rx: bad argument '%s'\n", argv[a]);
			return 2;
		}
	}
	static cd_bus b;
	if (cd_bus_init(&b, &c)) {
		fprintf(stderr, "drivers_hil: bad bus config\n");
		return 2;
	}
	int rc = cd_bus_open(&b);
	if (rc) {
		fprintf(stderr, "drivers_hil: open %s: %s\n", c.ifname, strerror(-rc));
		return 1;
	}
	fprintf(stderr, "ready\n");
	int64_t end = mono() + ms * 1000000;
	static cd_frame fr[256];
	char line[CD_CANDUMP_LINE_MAX];
	long got = 0;
	int64_t last_rx = mono();
	while (got < n && mono() < end) {
		int k = cd_bus_drain(&b, fr, 256);
		if (k < 0)
			fprintf(stderr, "drain: %s\n", strerror(-k));
		for (int i = 0; i < k; i++) {
			if (fr[i].t_ns == 0)
				fprintf(stderr, "frame without timestamp\n");
			if (!quiet && cd_candump_format(&fr[i], c.ifname, line, sizeof line) > 0)
				fputs(line, stdout);
		}
		if (k > 0)
			last_rx = mono();
		else
			cd_bus_sync_drops(&b);
		got = (long)(b.stats.rx_frames + b.stats.rx_drops);
		/* A flood that the kernel partly dropped may end short of n: stop
		 * once the sender has been silent for 500 ms. */
		if (k <= 0 && got > 0 && mono() - last_rx > 500000000)
			break;
		struct timespec ts = {0, (slow_us ? slow_us : 50) * 1000};
		nanosleep(&ts, NULL);
	}
	cd_bus_sync_drops(&b);
	print_stats(&b);
	cd_bus_close(&b);
	return 0;
}

/* ------------------------------------------------------------------ rig */

static const char *BUS_IF[4] = {"vcan0", "vcan1", "vcan2", "vcan3"};
static const uint32_t BUS_ID[4] = {0x100, 0x110, 0x120, 0x130};

/* Calibration file: for each sensor a line with its name, then six lines of
 * six numbers (rows Fx..Mz).  Sensors not in the file keep the identity. */
static double calib[3][6][6];

static int read_calib(const char *path)
{
	static const char *fn[3] = {"base_ft", "ee_ft", "ui_ft"};
	FILE *f = fopen(path, "r");
	if (!f)
		return -1;
	char name[64];
	while (fscanf(f, "%63s", name) == 1) {
		int s;
		for (s = 0; s < 3 && strcmp(name, fn[s]); s++)
			;
		if (s == 3) {
			fclose(f);
			return -1;
		}
		for (int r = 0; r < 6; r++)
			for (int c = 0; c < 6; c++)
				if (fscanf(f, "%lf", &calib[s][r][c]) != 1) {
					fclose(f);
					return -1;
				}
	}
	fclose(f);
	return 0;
}


static int cmd_rig(int argc, char **argv)
{
	long n = 1, ms = 5000;
	for (int s = 0; s < 3; s++)
		for (int k = 0; k < 6; k++)
			calib[s][k][k] = 1.0;
	for (int a = 0; a < argc; a++) {
		if (!strcmp(argv[a], "--n") && a + 1 < argc)
			n = atol(argv[++a]);
		else if (!strcmp(argv[a], "--ms") && a + 1 < argc)
			ms = atol(argv[++a]);
		else if (!strcmp(argv[a], "--calib") && a + 1 < argc && read_calib(argv[++a])) {
			fprintf(stderr, "drivers_hil: cannot read calibration file %s\n", argv[a]);
			return 2;
		}
	}
	cd_dbc db;
	cd_devset *ds;
	char err[256];
	if (cd_dbc_load(&db, "config/rig.dbc", err, sizeof err) || rig_devset(&db, (const double (*)[6][6])calib, &ds, err, sizeof err)) {
		fprintf(stderr, "drivers_hil: %s\n", err);
		return 1;
	}
	static cd_bus bus[4];
	for (int k = 0; k < 4; k++) {
		cd_bus_config c;
		memset(&c, 0, sizeof c);
		snprintf(c.ifname, sizeof c.ifname, "%s", BUS_IF[k]);
		c.fd = true;
		c.n_ids = 1;
		c.ids[0] = BUS_ID[k];
		c.error_frames = true;
		c.bus_index = (uint8_t)k;
		int rc = cd_bus_init(&bus[k], &c);
		if (!rc)
			rc = cd_bus_open(&bus[k]);
		if (rc) {
			fprintf(stderr, "drivers_hil: open %s: %s\n", c.ifname, strerror(-rc));
			return 1;
		}
	}
	fprintf(stderr, "ready\n");
	int64_t end = mono() + ms * 1000000;
	long got = 0;
	static cd_frame fr[64];
	while (got < n && mono() < end) {
		for (int k = 0; k < 4; k++) {
			int m = cd_bus_drain(&bus[k], fr, 64);
			for (int i = 0; i < m; i++) {
				got++;
				int rc = cd_devset_feed(ds, &fr[i]);
				cd_devset_update(ds, fr[i].t_ns);
				printf("frame bus=%u id=%03X ts=%s used=%d", fr[i].bus, fr[i].id, fr[i].t_ns ? "yes" : "no", rc);
				/* The devices fed by this frame, with the values they now hold. */
				const cd_dbc_message *msg = cd_dbc_find(&db, fr[i].id, false);
				for (unsigned d = 0; msg && d < cd_devset_count(ds, CD_DEV_JOINT); d++) {
					char sig[16];
					snprintf(sig, sizeof sig, "J%u_POS", d + 1);
					if (!cd_dbc_find_signal(&db, msg, sig))
						continue;
					cd_joint_sample s;
					cd_devset_joint(ds, d, &s);
					printf(" J%u_POS=%.17g J%u_VEL=%.17g J%u_TAU=%.17g", d + 1, s.q.v, d + 1, s.dq.v, d + 1,
					       s.tau.v);
					if (s.q.t_ns != fr[i].t_ns || s.stale)
						printf(" J%u_STALE=1", d + 1);
				}
				static const char *fp[3] = {"BASE_FT", "EE_FT", "UI_FT"};
				for (unsigned d = 0; msg && d < cd_devset_count(ds, CD_DEV_FT); d++) {
					char sig[16];
					snprintf(sig, sizeof sig, "%s_G0", fp[d]);
					if (!cd_dbc_find_signal(&db, msg, sig))
						continue;
					cd_ft_sample s;
					cd_devset_ft(ds, d, &s);
					for (int g = 0; g < 6; g++)
						printf(" %s_G%d=%.17g %s_W%d=%.17g", fp[d], g, s.g[g], fp[d], g, s.w[g]);
					printf(" %s_SEQ=%u", fp[d], s.seq);
				}
				printf("\n");
			}
		}
		struct timespec ts = {0, 100000};
		nanosleep(&ts, NULL);
	}
	for (int k = 0; k < 4; k++)
		print_stats(&bus[k]);
	cd_devset_stats st;
	cd_devset_stats_get(ds, &st);
	printf("devset frames=%llu used=%llu bad_len=%llu bad_kind=%llu unknown=%llu\n",
	       (unsigned long long)st.frames, (unsigned long long)st.used, (unsigned long long)st.bad_len,
	       (unsigned long long)st.bad_kind, (unsigned long long)st.unknown_id);
	for (unsigned d = 0; d < cd_devset_count(ds, CD_DEV_JOINT); d++) {
		cd_dev_stats s;
		cd_devset_dev_stats(ds, CD_DEV_JOINT, d, &s);
		printf("joint%u samples=%llu gaps=%llu repeats=%llu oor=%llu\n", d + 1, (unsigned long long)s.samples,
		       (unsigned long long)s.seq_gaps, (unsigned long long)s.seq_repeats,
		       (unsigned long long)s.out_of_range);
	}
	cd_devset_free(ds);
	cd_dbc_free(&db);
	return 0;
}

/* -------------------------------------------------------------- recover */

static int cmd_recover(int argc, char **argv)
{
	cd_bus_config c;
	memset(&c, 0, sizeof c);
	long ms = 3000;
	if (argc < 1)
		return 2;
	snprintf(c.ifname, sizeof c.ifname, "%s", argv[0]);
	c.accept_all = true;
	c.error_frames = true;
	c.backoff_min_ns = 5000000;
	c.backoff_max_ns = 80000000;
	for (int a = 1; a < argc; a++) {
		if (!strcmp(argv[a], "--ms") && a + 1 < argc)
			ms = atol(argv[++a]);
		else if (!strcmp(argv[a], "--fd"))
			c.fd = true;
	}
	static cd_bus b;
	cd_bus_init(&b, &c);
	int rc = cd_bus_open(&b);
	if (rc)
		fprintf(stderr, "initial open: %s (will retry)\n", strerror(-rc));
	fprintf(stderr, "ready\n");
	fflush(stderr);
	cd_bus_state last = b.stats.state;
	printf("state %s\n", cd_bus_state_name(last));
	int64_t end = mono() + ms * 1000000;
	static cd_frame fr[64];
	char line[CD_CANDUMP_LINE_MAX];
	cd_frame tx;
	memset(&tx, 0, sizeof tx);
	tx.id = 0x321;
	tx.len = 1;
	unsigned long ticks = 0;
	bool quit = false;
	while (!quit && mono() < end) {
		int k = cd_bus_drain(&b, fr, 64);
		for (int i = 0; i < k; i++) {
			if (fr[i].id == 0x7EF)
				quit = true; /* the test's end marker */
			else if (fr[i].id != 0x321 && cd_candump_format(&fr[i], c.ifname, line, sizeof line) > 0)
				printf("rx %s", line);
		}
		cd_bus_service(&b, mono());
		if (ticks++ % 10 == 0) {
			tx.data[0] = (uint8_t)ticks;
			cd_bus_send(&b, &tx);
		}
		if (b.stats.state != last) {
			last = b.stats.state;
			printf("state %s errno=%d\n", cd_bus_state_name(last), b.stats.last_errno);
		}
		fflush(stdout);
		struct timespec ts = {0, 1000000};
		nanosleep(&ts, NULL);
	}
	print_stats(&b);
	printf("attempts=%llu\n", (unsigned long long)b.stats.reopen_attempts);
	cd_bus_close(&b);
	return 0;
}

/* Reads a candump log and writes it back through cd_candump_parse and
 * cd_candump_format (a normal form to compare logs from different writers). */
static int cmd_parse(int argc, char **argv)
{
	FILE *f = argc > 0 ? fopen(argv[0], "r") : stdin;
	if (!f) {
		perror(argv[0]);
		return 1;
	}
	char *line = NULL, out[CD_CANDUMP_LINE_MAX], err[160];
	size_t cap = 0;
	ssize_t n;
	unsigned long no = 0;
	int rc = 0;
	while ((n = getline(&line, &cap, f)) >= 0) {
		cd_candump_rec r;
		no++;
		int k = cd_candump_parse(line, (size_t)n, &r, err, sizeof err);
		if (k < 0) {
			fprintf(stderr, "%s:%lu: %s\n", argc > 0 ? argv[0] : "<stdin>", no, err);
			rc = 1;
		} else if (k == 0 && cd_candump_format(&r.frame, r.iface, out, sizeof out) > 0) {
			fputs(out, stdout);
		}
	}
	free(line);
	if (f != stdin)
		fclose(f);
	return rc;
}

int main(int argc, char **argv)
{
	setvbuf(stdout, NULL, _IOLBF, 0);
	if (argc >= 2 && !strcmp(argv[1], "rx"))
		return cmd_rx(argc - 2, argv + 2);
	if (argc >= 2 && !strcmp(argv[1], "rig"))
		return cmd_rig(argc - 2, argv + 2);
	if (argc >= 2 && !strcmp(argv[1], "recover"))
		return cmd_recover(argc - 2, argv + 2);
	if (argc >= 2 && !strcmp(argv[1], "parse"))
		return cmd_parse(argc - 2, argv + 2);
	fprintf(stderr, "usage: drivers_hil rx|rig|recover ...\n");
	return 2;
}
