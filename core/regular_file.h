/* Opening a file that a configuration names (the configuration itself, the
 * URDF, the DBC, a mesh, a log): only a regular file, opened without
 * blocking (a FIFO or a device given by mistake, or by someone, must not hang
 * the start before the robot is touched, nor feed it without end), and no
 * larger than its kind's cap, all checked before a byte is read. C and C++;
 * header only, so every layer can use it.
 *
 *   FILE *f = cd_open_regular(path, CD_CAP_URDF, "the URDF", err, sizeof err);
 *
 * returns the file (close it with fclose), or NULL with "PATH: expected a
 * regular file for the URDF, got a FIFO" or "PATH: the URDF is N bytes,
 * above its cap of M" (errno set: ENOENT when it does not exist).
 */
#ifndef CONTACTD_CORE_REGULAR_FILE_H
#define CONTACTD_CORE_REGULAR_FILE_H

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* Caps, bytes: each far above what a real robot's file of the kind is (the
 * reference rig's largest: URDF 30 kB, DBC 20 kB, configuration 20 kB; the
 * largest published mesh, 29 MB), far below what would exhaust the host. */
#define CD_CAP_CONFIG (4LL << 20)
#define CD_CAP_URDF (16LL << 20)
#define CD_CAP_DBC (16LL << 20)
#define CD_CAP_MESH (64LL << 20)
#define CD_CAP_LOG (64LL << 30)

static inline const char *cd_file_kind(mode_t m)
{
	return S_ISDIR(m) ? "a directory" : S_ISFIFO(m) ? "a FIFO" : S_ISCHR(m) ? "a character device" :
	       S_ISBLK(m) ? "a block device" : S_ISSOCK(m) ? "a socket" : "not a regular file";
}

/* The checks alone on an open descriptor: 0, or -1 with err set and errno. */
static inline int cd_check_regular_fd(int fd, const char *path, long long cap, const char *what, char *err,
				      size_t errlen)
{
	struct stat st;
	if (fstat(fd, &st) != 0) {
		int e = errno;
		if (errlen)
			snprintf(err, errlen, "%s: cannot read %s: %s", path, what, strerror(e));
		errno = e;
		return -1;
	}
	if (!S_ISREG(st.st_mode)) {
		if (errlen)
			snprintf(err, errlen, "%s: expected a regular file for %s, got %s", path, what,
				 cd_file_kind(st.st_mode));
		errno = EINVAL;
		return -1;
	}
	if ((long long)st.st_size > cap) {
		if (errlen)
			snprintf(err, errlen, "%s: %s is %lld bytes, above its cap of %lld", path, what,
				 (long long)st.st_size, cap);
		errno = EFBIG;
		return -1;
	}
	return 0;
}

static inline FILE *cd_open_regular(const char *path, long long cap, const char *what, char *err, size_t errlen)
{
	int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
	if (fd < 0) {
		int e = errno;
		if (errlen)
			snprintf(err, errlen, "%s: cannot open %s: %s", path, what, strerror(e));
		errno = e;
		return NULL;
	}
	if (cd_check_regular_fd(fd, path, cap, what, err, errlen) != 0) {
		int e = errno;
		close(fd);
		errno = e;
		return NULL;
	}
	/* A regular file: blocking reads from here on, as stdio expects. */
	int fl = fcntl(fd, F_GETFL);
	if (fl >= 0)
		fcntl(fd, F_SETFL, fl & ~O_NONBLOCK);
	FILE *f = fdopen(fd, "rb");
	if (!f) {
		int e = errno;
		close(fd);
		if (errlen)
			snprintf(err, errlen, "%s: cannot read %s: %s", path, what, strerror(e));
		errno = e;
	}
	return f;
}

#endif
