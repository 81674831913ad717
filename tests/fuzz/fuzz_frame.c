/* libFuzzer target: the frame decoder and the device layer take arbitrary
 * frames (any id, kind, length, payload) on the reference rig's DBC and
 * count what they reject. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>

#include "drivers/dbc.h"
#include "drivers/devices.h"

static cd_dbc db, db2, db3;
static cd_devset *ds, *ds2, *ds3;

/* A third set of what real devices need: a CANopen drive (SYNC time base,
 * boot-up, heartbeat, EMCY) whose torque comes in a second PDO, a packet in
 * two frames with a header and a checksum, a masked 29-bit message of
 * varying length with state in its identifier. */
static const char *DEV_DBC =
    "BO_ 385 PDO1: 8 N\n"
    " SG_ POS : 0|32@1- (1E-06,0) [0|0] \"rev\" C\n"
    " SG_ VEL : 32|16@1- (1,0) [0|0] \"rpm\" C\n"
    "BO_ 641 PDO2: 2 N\n"
    " SG_ TAU : 0|16@1- (1,0) [0|0] \"mNm\" C\n"
    "BO_ 1 PART: 8 S\n"
    "BO_ 2684354305 PACKET: 16 S\n"
    " SG_ F0 : 15|16@0- (0.02,0) [0|0] \"N\" C\n"
    " SG_ F1 : 31|16@0- (0.02,0) [0|0] \"N\" C\n"
    " SG_ F2 : 47|16@0- (0.02,0) [0|0] \"N\" C\n"
    " SG_ F3 : 63|16@0- (0.0005,0) [0|0] \"Nm\" C\n"
    " SG_ F4 : 79|16@0- (0.0005,0) [0|0] \"Nm\" C\n"
    " SG_ F5 : 95|16@0- (1e300,0) [0|0] \"Nm\" C\n"
    "BO_ 2147483652 STATEFUL: 8 D\n"
    " SG_ A : 0|16@1- (0.01,0) [0|0] \"deg\" C\n"
    " SG_ AV : 16|16@1- (0.1,0) [0|0] \"deg/s\" C\n"
    " SG_ AT : 32|16@1- (0.01,0) [0|0] \"Nm\" C\n";

static void sigc(cd_sig_cfg *c, const char *m, const char *s)
{
	snprintf(c->message, CD_DBC_NAME_MAX, "%s", m);
	snprintf(c->signal, CD_DBC_NAME_MAX, "%s", s);
	c->max_age_ns = 2000000;
}

static void setup3(void)
{
	char err[256];
	if (cd_dbc_parse(&db3, DEV_DBC, strlen(DEV_DBC), "dev.dbc", err, sizeof err)) {
		fprintf(stderr, "fuzz_frame: %s\n", err);
		abort();
	}
	cd_joint_config j[2];
	memset(j, 0, sizeof j);
	snprintf(j[0].name, sizeof j[0].name, "drive");
	sigc(&j[0].pos, "PDO1", "POS");
	sigc(&j[0].vel, "PDO1", "VEL");
	sigc(&j[0].tau, "PDO2", "TAU");
	j[0].window_ns = 1000000;
	j[0].gear = 50;
	snprintf(j[1].name, sizeof j[1].name, "stateful");
	sigc(&j[1].pos, "STATEFUL", "A");
	sigc(&j[1].vel, "STATEFUL", "AV");
	sigc(&j[1].tau, "STATEFUL", "AT");
	j[1].chk.id_fault_mask = 0x00FF0000;
	cd_ft_config f;
	memset(&f, 0, sizeof f);
	snprintf(f.name, sizeof f.name, "packet_ft");
	for (int k = 0; k < 6; k++) {
		char n[4] = { 'F', (char)('0' + k), 0 };
		sigc(&f.gauge[k], "PACKET", n);
		f.calib[k][k] = 1; /* F5 x 1e300: the non-finite path */
	}
	cd_packet_cfg pk;
	memset(&pk, 0, sizeof pk);
	snprintf(pk.message, sizeof pk.message, "PACKET");
	snprintf(pk.part[0], sizeof pk.part[0], "PART");
	snprintf(pk.part[1], sizeof pk.part[1], "PART");
	pk.n_parts = 2;
	pk.header[0] = 0xAA;
	pk.n_header = 1;
	pk.checksum = CD_CSUM_SUM8;
	pk.window_ns = 1000000;
	cd_msg_opts mo[2];
	memset(mo, 0, sizeof mo);
	snprintf(mo[0].message, sizeof mo[0].message, "PDO1");
	mo[0].on_sync = true;
	mo[0].window_ns = 1000000;
	mo[0].min_len = 4;
	snprintf(mo[1].message, sizeof mo[1].message, "STATEFUL");
	mo[1].id_mask = 0x1F00FFFF;
	mo[1].min_len = 2;
	cd_node_cfg nd = { .bus = 0, .node = 1, .heartbeat_ns = 10000000 };
	snprintf(nd.device, sizeof nd.device, "drive");
	cd_devset_config dc;
	cd_devset_config_init(&dc);
	dc.joint = j;
	dc.n_joint = 2;
	dc.ft = &f;
	dc.n_ft = 1;
	dc.packet = &pk;
	dc.n_packet = 1;
	dc.msg = mo;
	dc.n_msg = 2;
	dc.node = &nd;
	dc.n_node = 1;
	dc.sync_id[0] = 0x80;
	if (cd_devset_init(&ds3, &db3, &dc, err, sizeof err)) {
		fprintf(stderr, "fuzz_frame: %s\n", err);
		abort();
	}
}

/* A second set whose F/T gauges span two frames (pairing by counter) and a
 * float torque sensor, on ids 0x20/0x21/0x30. */
static const char *SPLIT_DBC =
    "BO_ 32 FTA: 8 S\n"
    " SG_ SA : 0|8@1+ (1,0) [0|255] \"\" C\n"
    " SG_ G0 : 8|16@1- (1,0) [-30000|30000] \"\" C\n"
    " SG_ G1 : 24|16@1- (1,0) [-30000|30000] \"\" C\n"
    " SG_ G2 : 40|16@1- (1,0) [-30000|30000] \"\" C\n"
    "BO_ 33 FTB: 12 S\n"
    " SG_ SB : 0|8@1+ (1,0) [0|255] \"\" C\n"
    " SG_ G3 : 15|16@0- (1,0) [0|0] \"\" C\n"
    " SG_ G4 : 31|16@0- (1,0) [0|0] \"\" C\n"
    " SG_ G5 : 47|16@0- (1e300,0) [0|0] \"\" C\n"
    "BO_ 48 TQ: 4 T\n"
    " SG_ T : 0|32@1- (2,0) [0|0] \"Nm\" C\n"
    "SIG_VALTYPE_ 48 T : 1;\n";

static void setup2(void)
{
	char err[256];
	if (cd_dbc_parse(&db2, SPLIT_DBC, strlen(SPLIT_DBC), "split.dbc", err, sizeof err)) {
		fprintf(stderr, "fuzz_frame: %s\n", err);
		abort();
	}
	cd_ft_config f;
	memset(&f, 0, sizeof f);
	snprintf(f.name, sizeof f.name, "split_ft");
	for (int k = 0; k < 6; k++) {
		snprintf(f.gauge[k].message, CD_DBC_NAME_MAX, "%s", k < 3 ? "FTA" : "FTB");
		snprintf(f.gauge[k].signal, CD_DBC_NAME_MAX, "G%d", k);
		f.gauge[k].max_age_ns = 1000000;
		f.calib[k][(k + 2) % 6] = 1e-3 * (k + 1); /* gauge 5 x 1e300 overflows: non-finite path */
	}
	snprintf(f.seq[0].message, CD_DBC_NAME_MAX, "FTA");
	snprintf(f.seq[0].signal, CD_DBC_NAME_MAX, "SA");
	snprintf(f.seq[1].message, CD_DBC_NAME_MAX, "FTB");
	snprintf(f.seq[1].signal, CD_DBC_NAME_MAX, "SB");
	cd_torque_config t;
	memset(&t, 0, sizeof t);
	snprintf(t.name, sizeof t.name, "tq");
	snprintf(t.tau.message, CD_DBC_NAME_MAX, "TQ");
	snprintf(t.tau.signal, CD_DBC_NAME_MAX, "T");
	t.tau.max_age_ns = 1000000;
	if (cd_devset_init(&ds2, &db2, &(cd_devset_config){.ft = &f, .n_ft = 1, .torque = &t, .n_torque = 1}, err, sizeof err)) {
		fprintf(stderr, "fuzz_frame: %s\n", err);
		abort();
	}
}

static void setup(void)
{
	char err[256];
	if (cd_dbc_load(&db, "config/rig.dbc", err, sizeof err)) {
		fprintf(stderr, "fuzz_frame: %s (run from the repository root)\n", err);
		abort();
	}
	cd_joint_config j[7];
	memset(j, 0, sizeof j);
	static const char *jm[7] = {"BASE_HUB", "SHOULDER_HUB", "SHOULDER_HUB", "SHOULDER_HUB",
	                            "WRIST_HUB", "WRIST_HUB", "WRIST_HUB"};
	static const char *js[7] = {"BASE_SEQ", "SHOULDER_SEQ", "SHOULDER_SEQ", "SHOULDER_SEQ",
	                            "WRIST_SEQ", "WRIST_SEQ", "WRIST_SEQ"};
	for (int k = 0; k < 7; k++) {
		snprintf(j[k].name, sizeof j[k].name, "panda_joint%d", k + 1);
		snprintf(j[k].pos.message, CD_DBC_NAME_MAX, "%s", jm[k]);
		snprintf(j[k].pos.signal, CD_DBC_NAME_MAX, "J%d_POS", k + 1);
		snprintf(j[k].vel.message, CD_DBC_NAME_MAX, "%s", jm[k]);
		snprintf(j[k].vel.signal, CD_DBC_NAME_MAX, "J%d_VEL", k + 1);
		snprintf(j[k].tau.message, CD_DBC_NAME_MAX, "%s", jm[k]);
		snprintf(j[k].tau.signal, CD_DBC_NAME_MAX, "J%d_TAU", k + 1);
		snprintf(j[k].seq.message, CD_DBC_NAME_MAX, "%s", jm[k]);
		snprintf(j[k].seq.signal, CD_DBC_NAME_MAX, "%s", js[k]);
		j[k].pos.max_age_ns = j[k].vel.max_age_ns = j[k].tau.max_age_ns = 375000;
	}
	cd_ft_config f[3];
	memset(f, 0, sizeof f);
	static const char *fn[3] = {"base_ft", "ee_ft", "ui_ft"}, *fp[3] = {"BASE_FT", "EE_FT", "UI_FT"},
	                  *fmsg[3] = {"BASE_HUB", "TOOL_HUB", "TOOL_HUB"},
	                  *fseq[3] = {"BASE_SEQ", "TOOL_SEQ", "TOOL_SEQ"};
	for (int s = 0; s < 3; s++) {
		snprintf(f[s].name, sizeof f[s].name, "%s", fn[s]);
		for (int k = 0; k < 6; k++) {
			snprintf(f[s].gauge[k].message, CD_DBC_NAME_MAX, "%s", fmsg[s]);
			snprintf(f[s].gauge[k].signal, CD_DBC_NAME_MAX, "%s_G%d", fp[s], k);
			f[s].gauge[k].max_age_ns = 375000;
			f[s].calib[k][k] = 1e-3 * (k + 1);
			f[s].calib[k][(k + 1) % 6] = 1e-4;
		}
		snprintf(f[s].seq[0].message, CD_DBC_NAME_MAX, "%s", fmsg[s]);
		snprintf(f[s].seq[0].signal, CD_DBC_NAME_MAX, "%s", fseq[s]);
	}
	if (cd_devset_init(&ds, &db, &(cd_devset_config){.joint = j, .n_joint = 7, .ft = f, .n_ft = 3}, err, sizeof err)) {
		fprintf(stderr, "fuzz_frame: %s\n", err);
		abort();
	}
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	if (!ds) {
		setup();
		setup2();
		setup3();
	}
	if (size < 6)
		return 0;
	cd_frame f;
	memset(&f, 0, sizeof f);
	/* 2 bytes id (biased towards the rig's ids), 1 flags, 1 len, 2 time, payload. */
	uint16_t id = (uint16_t)(data[0] | data[1] << 8);
	f.id = (id & 0x8000) ? (0x100u + ((id & 0x3) << 4)) : (id & 0x7FF);
	f.flags = data[2];
	f.len = data[3] % 80; /* also lengths above 64: must not overrun */
	if (f.len > 64)
		f.len = 64;
	f.t_ns = (int64_t)(data[4] | data[5] << 8) * 1000;
	size_t n = size - 6 < 64 ? size - 6 : 64;
	memcpy(f.data, data + 6, n);
	cd_devset_feed(ds, &f);
	cd_devset_update(ds, f.t_ns + 100000);
	cd_frame g = f;
	g.id = 0x20 + (f.id & 0x1) + ((f.id & 0x2) ? 0x10 : 0); /* FTA, FTB, TQ */
	cd_devset_feed(ds2, &g);
	cd_devset_update(ds2, g.t_ns + 100000);
	if ((data[2] & 0x3F) == 0x3F)
		cd_devset_ft_tare(ds2, 0, 1 + data[3] % 4);
	cd_ft_sample fs;
	cd_devset_ft(ds2, 0, &fs);
	for (int k = 0; k < 6; k++)
		if (fs.t_ns && !isfinite(fs.w[k]))
			abort(); /* a non-finite wrench must never be published */
	/* The third set: one of its identifiers (SYNC, PDOs, heartbeat, EMCY,
	 * the packet's part, the masked message with any state bits). */
	static const uint32_t ids3[8] = { 0x80, 0x181, 0x281, 0x701, 0x081, 0x001, 0x00000004, 0x00420004 };
	cd_frame h = f;
	h.id = ids3[f.id & 7];
	h.flags = (uint8_t)((f.id & 7) >= 6 ? (f.flags | CD_FRAME_EFF) : (f.flags & ~CD_FRAME_EFF));
	h.bus = (uint8_t)(f.id >> 3 & 1);
	cd_devset_feed(ds3, &h);
	cd_devset_update(ds3, h.t_ns + 100000);
	for (unsigned i = 0; i < 2; i++) {
		cd_joint_sample js;
		cd_devset_joint(ds3, i, &js);
		if ((js.q.t_ns && !isfinite(js.q.v)) || (js.dq.t_ns && !isfinite(js.dq.v)) ||
		    (js.tau.t_ns && !isfinite(js.tau.v)))
			abort(); /* a non-finite joint value must never be published */
	}
	cd_devset_ft(ds3, 0, &fs);
	for (int k = 0; k < 6; k++)
		if (fs.t_ns && !isfinite(fs.w[k]))
			abort();
	const cd_dbc_message *m = cd_dbc_find(&db, f.id, (f.flags & CD_FRAME_EFF) != 0);
	if (m) {
		double v[64];
		uint8_t st[64];
		cd_dbc_decode(m, &db, &f, v, st, NULL);
	}
	return 0;
}
