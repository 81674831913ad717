/* contactd drivers: worst-case bus load (formulas in busload.h). */
#include "drivers/busload.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>

int cd_frame_bits(const cd_busload_msg *m, unsigned *nominal_bits, unsigned *data_bits)
{
	if (!m->fd) {
		if (m->len > 8)
			return -EINVAL;
		unsigned g = m->ext ? 54 : 34, n8 = 8u * m->len;
		*nominal_bits = g + n8 + 13 + (g + n8 - 1) / 4;
		*data_bits = 0;
		return 0;
	}
	if (m->len > 64)
		return -EINVAL;
	/* The controller pads to the next valid FD length. */
	uint8_t len = cd_dlc_to_len(cd_len_to_dlc(m->len, true), true);
	unsigned A = m->ext ? 36 : 17;
	unsigned D = 5 + 8u * len;
	unsigned S = (A + D - 1) / 4;
	unsigned SA = (A - 1) / 4;
	unsigned SD = S - SA;
	unsigned crc = len <= 16 ? 17 : 21;
	unsigned F = (4 + crc + 3) / 4;
	unsigned nom = A + SA + 13;
	unsigned dat = D + SD + 4 + crc + F;
	if (m->brs) {
		*nominal_bits = nom;
		*data_bits = dat;
	} else {
		*nominal_bits = nom + dat;
		*data_bits = 0;
	}
	return 0;
}

double cd_frame_time(const cd_busload_msg *m, double nominal_bps, double data_bps)
{
	unsigned nb, db;
	if (!(nominal_bps > 0) || cd_frame_bits(m, &nb, &db))
		return -1.0;
	if (db && !(data_bps > 0))
		return -1.0;
	return nb / nominal_bps + (db ? db / data_bps : 0.0);
}

double cd_busload(const cd_busload_msg *msgs, size_t n, double nominal_bps, double data_bps)
{
	double load = 0.0;
	for (size_t k = 0; k < n; k++) {
		double t = cd_frame_time(&msgs[k], nominal_bps, data_bps);
		if (t < 0 || !(msgs[k].rate_hz >= 0) || !isfinite(msgs[k].rate_hz))
			return -1.0;
		load += t * msgs[k].rate_hz;
	}
	return load;
}

cd_load_verdict cd_busload_verdict(double load)
{
	if (load > CD_BUSLOAD_LIMIT)
		return CD_LOAD_OVER;
	if (load > CD_BUSLOAD_WARN)
		return CD_LOAD_WARN;
	return CD_LOAD_OK;
}

int cd_busload_check(const char *bus, double load, double nominal_bps, double data_bps, bool force,
                     char *msg, size_t msgsz)
{
	cd_load_verdict v = cd_busload_verdict(load);
	if (msgsz) {
		const char *what = v == CD_LOAD_OK     ? ""
		                   : v == CD_LOAD_WARN ? " -- above 80 %, little margin for retransmissions"
		                   : force             ? " -- above 100 %, cannot work on real hardware (forced)"
		                                       : " -- above 100 %, cannot work on real hardware";
		snprintf(msg, msgsz, "bus %s: load %.1f %% (worst case, %.0f kbit/s / %.0f kbit/s)%s",
		         bus ? bus : "?", 100.0 * load, nominal_bps / 1e3, data_bps / 1e3, what);
	}
	if (v == CD_LOAD_OK)
		return 0;
	if (v == CD_LOAD_OVER && !force)
		return -E2BIG;
	return 1;
}

int cd_busload_from_dbc(const cd_dbc_message *m, double rate_hz, cd_busload_msg *out)
{
	if (!m || !out)
		return -EINVAL;
	out->ext = m->ext;
	out->fd = m->fd;
	out->brs = m->fd;
	out->len = m->len;
	out->rate_hz = rate_hz;
	return 0;
}
