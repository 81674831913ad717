/* libFuzzer target: the frame decoder and the device layer take arbitrary
 * frames (any id, kind, length, payload) on the reference rig's DBC and
 * count what they reject. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drivers/dbc.h"
#include "drivers/devices.h"

static cd_dbc db;
static cd_devset *ds;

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
		snprintf(j[k].pos.message, CD_NAME_MAX, "%s", jm[k]);
		snprintf(j[k].pos.signal, CD_NAME_MAX, "J%d_POS", k + 1);
		snprintf(j[k].vel.message, CD_NAME_MAX, "%s", jm[k]);
		snprintf(j[k].vel.signal, CD_NAME_MAX, "J%d_VEL", k + 1);
		snprintf(j[k].tau.message, CD_NAME_MAX, "%s", jm[k]);
		snprintf(j[k].tau.signal, CD_NAME_MAX, "J%d_TAU", k + 1);
		snprintf(j[k].seq.message, CD_NAME_MAX, "%s", jm[k]);
		snprintf(j[k].seq.signal, CD_NAME_MAX, "%s", js[k]);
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
			snprintf(f[s].gauge[k].message, CD_NAME_MAX, "%s", fmsg[s]);
			snprintf(f[s].gauge[k].signal, CD_NAME_MAX, "%s_G%d", fp[s], k);
			f[s].gauge[k].max_age_ns = 375000;
			f[s].calib[k][k] = 1e-3 * (k + 1);
			f[s].calib[k][(k + 1) % 6] = 1e-4;
		}
		snprintf(f[s].seq[0].message, CD_NAME_MAX, "%s", fmsg[s]);
		snprintf(f[s].seq[0].signal, CD_NAME_MAX, "%s", fseq[s]);
	}
	if (cd_devset_init(&ds, &db, j, 7, f, 3, NULL, 0, err, sizeof err)) {
		fprintf(stderr, "fuzz_frame: %s\n", err);
		abort();
	}
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	if (!ds)
		setup();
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
	const cd_dbc_message *m = cd_dbc_find(&db, f.id, (f.flags & CD_FRAME_EFF) != 0);
	if (m) {
		double v[64];
		uint8_t st[64];
		cd_dbc_decode(m, &db, &f, v, st, NULL);
	}
	return 0;
}
