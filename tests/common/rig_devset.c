#include "tests/common/rig_devset.h"

#include <stdio.h>
#include <string.h>

int rig_devset(const cd_dbc *db, const double (*calib)[6][6], cd_devset **ds,
               char *err, size_t errsz)
{
	cd_joint_config j[7];
	static const char *jm[7] = {"BASE_HUB", "SHOULDER_HUB", "SHOULDER_HUB", "SHOULDER_HUB",
	                            "WRIST_HUB", "WRIST_HUB", "WRIST_HUB"};
	static const char *js[7] = {"BASE_SEQ", "SHOULDER_SEQ", "SHOULDER_SEQ", "SHOULDER_SEQ",
	                            "WRIST_SEQ", "WRIST_SEQ", "WRIST_SEQ"};
	memset(j, 0, sizeof j);
	for (int k = 0; k < 7; k++) {
		snprintf(j[k].name, sizeof j[k].name, "panda_joint%d", k + 1);
		cd_sig_cfg *c[3] = {&j[k].pos, &j[k].vel, &j[k].tau};
		const char *suf[3] = {"POS", "VEL", "TAU"};
		for (int i = 0; i < 3; i++) {
			snprintf(c[i]->message, CD_DBC_NAME_MAX, "%s", jm[k]);
			snprintf(c[i]->signal, CD_DBC_NAME_MAX, "J%d_%s", k + 1, suf[i]);
			c[i]->max_age_ns = 375000;
		}
		snprintf(j[k].seq.message, CD_DBC_NAME_MAX, "%s", jm[k]);
		snprintf(j[k].seq.signal, CD_DBC_NAME_MAX, "%s", js[k]);
	}
	cd_ft_config f[3];
	memset(f, 0, sizeof f);
	static const char *fn[3] = {"base_ft", "ee_ft", "ui_ft"}, *fp[3] = {"BASE_FT", "EE_FT", "UI_FT"},
	                  *fm[3] = {"BASE_HUB", "TOOL_HUB", "TOOL_HUB"},
	                  *fs[3] = {"BASE_SEQ", "TOOL_SEQ", "TOOL_SEQ"};
	for (int s = 0; s < 3; s++) {
		snprintf(f[s].name, sizeof f[s].name, "%s", fn[s]);
		for (int k = 0; k < 6; k++) {
			snprintf(f[s].gauge[k].message, CD_DBC_NAME_MAX, "%s", fm[s]);
			snprintf(f[s].gauge[k].signal, CD_DBC_NAME_MAX, "%s_G%d", fp[s], k);
			f[s].gauge[k].max_age_ns = 375000;
			for (int i = 0; i < 6; i++)
				f[s].calib[k][i] = calib ? calib[s][k][i] : (i == k ? 1e-3 : 1e-5 * (i + 1));
		}
		snprintf(f[s].seq[0].message, CD_DBC_NAME_MAX, "%s", fm[s]);
		snprintf(f[s].seq[0].signal, CD_DBC_NAME_MAX, "%s", fs[s]);
	}
	return cd_devset_init(ds, db, &(cd_devset_config){.joint = j, .n_joint = 7, .ft = f, .n_ft = 3}, err, errsz);
}
