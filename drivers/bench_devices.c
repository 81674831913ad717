/* What a device of each kind costs per tick (make bench): prints a table and
 * writes DIR/devices.json.
 *
 * Each device is built from its profile's DBC as rig_cots uses it, fed the
 * frames one tick of the loop brings it (its traffic at 1 kHz), then the
 * set is updated -- cd_devset_feed and cd_devset_update, the drivers' part
 * of a tick. Median and p99 over 10^5 ticks, ns per device per tick:
 *
 *   CiA 402 drive    its SYNC and one TPDO1 (8 bytes) after it; a heartbeat
 *                    every 100 ticks
 *   ODrive axis      encoder estimates and torques (two messages paired in
 *                    one period); a heartbeat every 100 ticks
 *   ATI F/T          the two answer frames of a poll every other tick
 *                    (paired by time, calibration)
 *   Robotous RFT     its 16-byte packet in two frames, reassembled
 *   reference hub    one 32-byte FD frame of the reference rig (three joints)
 *
 * The transmit phase's cost is the daemon's (daemon/bench_daemon.c measures
 * the whole tick). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "drivers/devices.h"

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

static void set(cd_sig_cfg *c, const char *m, const char *s)
{
	memset(c, 0, sizeof *c);
	snprintf(c->message, sizeof c->message, "%s", m);
	snprintf(c->signal, sizeof c->signal, "%s", s);
	c->max_age_ns = 2500000;
}

static cd_frame frame(uint32_t id, uint8_t len, uint8_t bus, uint8_t seed)
{
	cd_frame f;
	memset(&f, 0, sizeof f);
	f.id = id;
	f.len = len;
	f.bus = bus;
	for (int b = 0; b < len; b++)
		f.data[b] = (uint8_t)(b * 7 + seed);
	return f;
}

enum { TICKS = 100000 };

typedef struct {
	const char *name;
	double      med, p99;
	unsigned    frames_per_tick_x100;
} result;

/* Feeds tick k's frames (fill gives them, returns how many) and updates. */
static void run(cd_devset *ds, int (*fill)(cd_frame *f, long k, int64_t t), result *r)
{
	static int64_t v[TICKS];
	cd_frame f[8];
	long nf = 0;
	for (long k = 0; k < TICKS; k++) {
		int64_t t = 1000000000LL + k * 1000000LL;
		int n = fill(f, k, t);
		nf += n;
		int64_t a = now_ns();
		for (int i = 0; i < n; i++)
			cd_devset_feed(ds, &f[i]);
		cd_devset_update(ds, t + 500000);
		v[k] = now_ns() - a;
	}
	qsort(v, TICKS, sizeof v[0], cmp64);
	r->med = (double)v[TICKS / 2];
	r->p99 = (double)v[(size_t)(0.99 * (TICKS - 1))];
	r->frames_per_tick_x100 = (unsigned)(100 * nf / TICKS);
}

static int fill_cia402(cd_frame *f, long k, int64_t t)
{
	int n = 0;
	f[n] = frame(0x080, 0, 0, 0);   /* its SYNC (the bus's; the drive's sample time) */
	f[n++].t_ns = t + 5000;
	f[n] = frame(0x181, 8, 0, (uint8_t)k);
	f[n++].t_ns = t + 140000;
	if (k % 100 == 0) {
		f[n] = frame(0x701, 1, 0, 0);
		f[n].data[0] = 5;
		f[n++].t_ns = t + 3000;
	}
	return n;
}

static int fill_odrive(cd_frame *f, long k, int64_t t)
{
	int n = 0;
	f[n] = frame(0x009, 8, 0, (uint8_t)k);
	f[n].data[3] = 0x3F; /* finite floats */
	f[n].data[7] = 0x3F;
	f[n++].t_ns = t + 100000;
	f[n] = frame(0x01C, 8, 0, (uint8_t)k);
	f[n].data[3] = 0x3F;
	f[n].data[7] = 0x3F;
	f[n++].t_ns = t + 240000;
	if (k % 100 == 0) {
		f[n] = frame(0x001, 8, 0, 0);
		memset(f[n].data, 0, 8);
		f[n++].t_ns = t + 5000;
	}
	return n;
}

static int fill_ati(cd_frame *f, long k, int64_t t)
{
	if (k % 2)
		return 0;
	f[0] = frame(0x7F0, 8, 0, (uint8_t)k);
	f[0].data[0] = f[0].data[1] = 0; /* status */
	f[0].t_ns = t + 200000;
	f[1] = frame(0x7F1, 6, 0, (uint8_t)(k + 1));
	f[1].t_ns = t + 340000;
	return 2;
}

static int fill_rft(cd_frame *f, long k, int64_t t)
{
	f[0] = frame(0x001, 8, 1, (uint8_t)k);
	f[0].data[0] = 0x0B;
	f[0].t_ns = t + 300000;
	f[1] = frame(0x002, 8, 1, (uint8_t)(k + 3));
	f[1].data[5] = 0; /* no overload */
	f[1].t_ns = t + 440000;
	return 2;
}

static cd_dbc g_rig;
static int fill_hub(cd_frame *f, long k, int64_t t)
{
	f[0] = frame(g_rig.messages[1].id, 32, 0, (uint8_t)k);
	f[0].flags = CD_FRAME_FD | CD_FRAME_BRS;
	f[0].data[5] = f[0].data[15] = f[0].data[25] = 0;
	f[0].t_ns = t + 80000;
	return 1;
}

static int load(cd_dbc *db, const char *path)
{
	char err[512];
	if (cd_dbc_load(db, path, err, sizeof err)) {
		fprintf(stderr, "bench_devices: %s\n", err);
		return -1;
	}
	return 0;
}

static int make(cd_devset **ds, const cd_dbc *db, const cd_devset_config *dc)
{
	char err[512];
	if (cd_devset_init(ds, db, dc, err, sizeof err)) {
		fprintf(stderr, "bench_devices: %s\n", err);
		return -1;
	}
	return 0;
}

int main(int argc, char **argv)
{
	const char *dir = argc > 1 ? argv[1] : "build/bench";
	result r[5];
	memset(r, 0, sizeof r);
	cd_dbc db[5];
	cd_devset *ds[5] = { 0 };
	memset(db, 0, sizeof db);

	/* CiA 402: node 1 of rig_cots, on SYNC. */
	if (load(&db[0], "config/rig_cots/drives_can0.dbc"))
		return 1;
	{
		cd_joint_config j;
		memset(&j, 0, sizeof j);
		strcpy(j.name, "joint");
		set(&j.pos, "N1_TPDO1", "N1_POSITION_ACTUAL_VALUE");
		set(&j.vel, "N1_TPDO1", "N1_VL_VELOCITY_ACTUAL_VALUE");
		set(&j.tau, "N1_TPDO1", "N1_TORQUE_ACTUAL_VALUE");
		cd_msg_opts mo = { .bus = 0, .on_sync = true, .window_ns = 1000000 };
		strcpy(mo.message, "N1_TPDO1");
		cd_node_cfg nd = { .bus = 0, .node = 1, .heartbeat_ns = 100000000 };
		strcpy(nd.device, "joint");
		cd_devset_config dc;
		cd_devset_config_init(&dc);
		dc.joint = &j;
		dc.n_joint = 1;
		dc.msg = &mo;
		dc.n_msg = 1;
		dc.node = &nd;
		dc.n_node = 1;
		dc.sync_id[0] = 0x80;
		if (make(&ds[0], &db[0], &dc))
			return 1;
		r[0].name = "CiA 402 drive (TPDO1 on SYNC, heartbeat)";
		run(ds[0], fill_cia402, &r[0]);
	}
	/* ODrive axis 0, its published DBC. */
	if (load(&db[1], "config/profiles/odrive/odrive-cansimple-0.6.10.dbc"))
		return 1;
	{
		cd_joint_config j;
		memset(&j, 0, sizeof j);
		strcpy(j.name, "axis0");
		set(&j.pos, "Axis0_Get_Encoder_Estimates", "Pos_Estimate");
		set(&j.vel, "Axis0_Get_Encoder_Estimates", "Vel_Estimate");
		set(&j.tau, "Axis0_Get_Torques", "Torque_Estimate");
		set(&j.chk.status, "Axis0_Heartbeat", "Axis_Error");
		j.chk.fault_mask = 0xFFFFFFFF;
		j.window_ns = 1000000;
		j.gear = 9;
		cd_devset_config dc;
		cd_devset_config_init(&dc);
		dc.joint = &j;
		dc.n_joint = 1;
		if (make(&ds[1], &db[1], &dc))
			return 1;
		r[1].name = "ODrive axis (two messages paired, heartbeat)";
		run(ds[1], fill_odrive, &r[1]);
	}
	/* ATI: two answer frames per poll, paired by time. */
	if (load(&db[2], "config/profiles/ati_ft_can/ati_ft_can.dbc"))
		return 1;
	{
		cd_ft_config f;
		memset(&f, 0, sizeof f);
		strcpy(f.name, "ati");
		const char *m[6] = { "ATI_FT_GAGES_A", "ATI_FT_GAGES_B", "ATI_FT_GAGES_A",
			             "ATI_FT_GAGES_B", "ATI_FT_GAGES_A", "ATI_FT_GAGES_B" };
		for (int k = 0; k < 6; k++) {
			char s[8];
			snprintf(s, sizeof s, "ATI_G%d", k);
			set(&f.gauge[k], m[k], s);
			for (int c = 0; c < 6; c++)
				f.calib[k][c] = k == c ? 0.1 : 0.001 * (k + c);
		}
		set(&f.chk.status, "ATI_FT_GAGES_A", "ATI_STATUS");
		f.chk.fault_mask = 0x18FE;
		f.window_ns = 2000000;
		cd_devset_config dc;
		cd_devset_config_init(&dc);
		dc.ft = &f;
		dc.n_ft = 1;
		if (make(&ds[2], &db[2], &dc))
			return 1;
		r[2].name = "ATI F/T (two answer frames every other tick)";
		run(ds[2], fill_ati, &r[2]);
	}
	/* RFT: the packet reassembled. */
	if (load(&db[3], "config/profiles/robotous_rft/robotous_rft.dbc"))
		return 1;
	{
		cd_ft_config f;
		memset(&f, 0, sizeof f);
		strcpy(f.name, "rft");
		const char *s[6] = { "RFT_FX", "RFT_FY", "RFT_FZ", "RFT_TX", "RFT_TY", "RFT_TZ" };
		for (int k = 0; k < 6; k++) {
			set(&f.gauge[k], "RFT_FT_PACKET", s[k]);
			f.calib[k][k] = 1;
		}
		set(&f.chk.status, "RFT_FT_PACKET", "RFT_OVERLOAD");
		f.chk.fault_mask = 0x3F;
		cd_packet_cfg p;
		memset(&p, 0, sizeof p);
		strcpy(p.message, "RFT_FT_PACKET");
		strcpy(p.part[0], "RFT_OUT_1");
		strcpy(p.part[1], "RFT_OUT_2");
		p.n_parts = 2;
		p.header[0] = 0x0B;
		p.n_header = 1;
		p.window_ns = 1000000;
		cd_devset_config dc;
		cd_devset_config_init(&dc);
		dc.ft = &f;
		dc.n_ft = 1;
		dc.packet = &p;
		dc.n_packet = 1;
		if (make(&ds[3], &db[3], &dc))
			return 1;
		r[3].name = "Robotous RFT (16-byte packet in two frames)";
		run(ds[3], fill_rft, &r[3]);
	}
	/* The reference rig's shoulder hub: three joints in one FD frame. */
	if (load(&g_rig, "config/rig.dbc"))
		return 1;
	{
		cd_joint_config j[3];
		memset(j, 0, sizeof j);
		for (int k = 0; k < 3; k++) {
			char s[16];
			snprintf(j[k].name, sizeof j[k].name, "j%d", k + 2);
			snprintf(s, sizeof s, "J%d_POS", k + 2);
			set(&j[k].pos, "SHOULDER_HUB", s);
			snprintf(s, sizeof s, "J%d_VEL", k + 2);
			set(&j[k].vel, "SHOULDER_HUB", s);
			snprintf(s, sizeof s, "J%d_TAU", k + 2);
			set(&j[k].tau, "SHOULDER_HUB", s);
		}
		set(&j[0].seq, "SHOULDER_HUB", "SHOULDER_SEQ");
		cd_devset_config dc;
		cd_devset_config_init(&dc);
		dc.joint = j;
		dc.n_joint = 3;
		if (make(&ds[4], &g_rig, &dc))
			return 1;
		r[4].name = "reference hub (3 joints in one 32-byte FD frame), per joint";
		run(ds[4], fill_hub, &r[4]);
		r[4].med /= 3;
		r[4].p99 /= 3;
	}
	char cpu[256] = "?";
	FILE *ci = fopen("/proc/cpuinfo", "r");
	if (ci) {
		char line[512];
		while (fgets(line, sizeof line, ci))
			if (!strncmp(line, "model name", 10)) {
				char *c = strchr(line, ':');
				snprintf(cpu, sizeof cpu, "%.200s", c ? c + 2 : line);
				cpu[strcspn(cpu, "\n")] = 0;
				break;
			}
		fclose(ci);
	}
	printf("device cost per tick (cd_devset_feed of a tick's frames + cd_devset_update), %s:\n", cpu);
	printf("  %-62s %9s %9s %8s\n", "device", "p50 ns", "p99 ns", "frames");
	for (int i = 0; i < 5; i++)
		printf("  %-62s %9.0f %9.0f %8.2f\n", r[i].name, r[i].med, r[i].p99, r[i].frames_per_tick_x100 / 100.0);
	char path[512];
	snprintf(path, sizeof path, "%s/devices.json", dir);
	FILE *o = fopen(path, "w");
	if (!o) {
		fprintf(stderr, "bench_devices: cannot write %s\n", path);
		return 1;
	}
	static const char *const keys[5] = { "cia402_drive", "odrive_axis", "ati_ft", "robotous_rft", "reference_hub_joint" };
	fprintf(o, "{\"cpu\":\"%s\",\"ticks\":%d,\"per_tick_ns\":{", cpu, TICKS);
	for (int i = 0; i < 5; i++)
		fprintf(o, "%s\"%s\":{\"p50\":%.0f,\"p99\":%.0f,\"frames\":%.2f}", i ? "," : "", keys[i], r[i].med, r[i].p99,
		        r[i].frames_per_tick_x100 / 100.0);
	fprintf(o, "}}\n");
	fclose(o);
	for (int i = 0; i < 5; i++)
		cd_devset_free(ds[i]);
	for (int i = 0; i < 4; i++)
		cd_dbc_free(&db[i]);
	cd_dbc_free(&g_rig);
	return 0;
}
