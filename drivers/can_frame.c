/* contactd drivers: frame length helpers. */
#include "drivers/can_frame.h"

static const uint8_t fd_len[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};

uint8_t cd_dlc_to_len(uint8_t dlc, bool fd)
{
	if (dlc > 15)
		return 0;
	if (!fd)
		return dlc > 8 ? 8 : dlc;
	return fd_len[dlc];
}

uint8_t cd_len_to_dlc(uint8_t len, bool fd)
{
	if (len <= 8)
		return len;
	if (!fd || len > 64)
		return 0xFF;
	for (uint8_t d = 9; d < 16; d++)
		if (fd_len[d] >= len)
			return d;
	return 0xFF; /* unreachable: fd_len[15] == 64 */
}

bool cd_len_valid(uint8_t len, bool fd)
{
	if (len <= 8)
		return true;
	if (!fd || len > 64)
		return false;
	return fd_len[cd_len_to_dlc(len, true)] == len;
}

bool cd_frame_valid(const cd_frame *f)
{
	bool fd = f->flags & CD_FRAME_FD;
	if (f->flags & CD_FRAME_ERR)
		return !fd && f->id <= CD_ERR_MASK && f->len <= 8;
	if (f->id > ((f->flags & CD_FRAME_EFF) ? CD_EFF_MASK : CD_SFF_MASK))
		return false;
	if (!cd_len_valid(f->len, fd))
		return false;
	if (fd && (f->flags & CD_FRAME_RTR))
		return false;
	if (!fd && (f->flags & (CD_FRAME_BRS | CD_FRAME_ESI)))
		return false;
	return true;
}
