/* libFuzzer target: the DBC reader must reject or accept any text without
 * crashing, and a database it accepts must decode and encode any frame. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "drivers/dbc.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	cd_dbc db;
	char err[256];
	if (cd_dbc_parse(&db, (const char *)data, size, "fuzz.dbc", err, sizeof err) != 0) {
		if (err[0] == '\0')
			abort(); /* every failure must say why */
		return 0;
	}
	/* Exercise the codec on what was accepted, with a frame derived from the input. */
	cd_frame f;
	memset(&f, 0, sizeof f);
	for (size_t k = 0; k < sizeof f.data; k++)
		f.data[k] = size ? data[k % size] : 0;
	double vals[256];
	uint8_t st[256];
	for (uint32_t k = 0; k < db.n_messages; k++) {
		const cd_dbc_message *m = &db.messages[k];
		if (cd_dbc_find(&db, m->id, m->ext) != m)
			abort(); /* lookup must find every message */
		if (m->n_signals > 256)
			continue;
		f.id = m->id;
		f.len = m->len;
		f.flags = (uint8_t)((m->ext ? CD_FRAME_EFF : 0) | (m->fd ? CD_FRAME_FD : 0));
		int n = cd_dbc_decode(m, &db, &f, vals, st, NULL);
		if (n < 0)
			abort(); /* a frame of the right kind and length always decodes */
		cd_frame g;
		cd_dbc_encode(m, &db, vals, false, &g);
	}
	cd_dbc_free(&db);
	return 0;
}
