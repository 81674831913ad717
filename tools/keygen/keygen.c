/* contactd-keygen: a key pair for contactd's signed outputs (wire/sign.h).
 *
 *   contactd-keygen [--force] FILE
 *
 * Writes FILE, the 32-byte Ed25519 seed as hexadecimal text, readable by its
 * owner only (lcm.sign_key: the daemon's, owned by the user it runs as), and
 * FILE.pub, the public key, readable by all (lcm.public_key: what every
 * supervisor is given). Refuses to replace either unless --force. Exit status
 * 0, or 1 with one line of why.
 */
#include <errno.h>
#include <fcntl.h>
#include <sodium.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static int write_hex(const char *path, const unsigned char *b, size_t n, mode_t mode, int force)
{
	int fd = open(path, O_WRONLY | O_CREAT | O_CLOEXEC | O_NOFOLLOW | (force ? O_TRUNC : O_EXCL), mode);
	if (fd < 0) {
		fprintf(stderr, "contactd-keygen: %s: %s%s\n", path, strerror(errno),
			errno == EEXIST ? " (--force replaces it)" : "");
		return -1;
	}
	char text[2 * 64 + 2];
	sodium_bin2hex(text, sizeof text - 1, b, n);
	size_t len = strlen(text);
	text[len++] = '\n';
	int rc = (fchmod(fd, mode) == 0 && write(fd, text, len) == (ssize_t)len && fsync(fd) == 0) ? 0 : -1;
	if (rc)
		fprintf(stderr, "contactd-keygen: %s: cannot write: %s\n", path, strerror(errno));
	sodium_memzero(text, sizeof text);
	close(fd);
	return rc;
}

int main(int argc, char **argv)
{
	int force = argc == 3 && !strcmp(argv[1], "--force");
	if (argc != 2 + force || argv[argc - 1][0] == '-') {
		fprintf(stderr, "usage: contactd-keygen [--force] FILE   (writes FILE, the signing key, and FILE.pub)\n");
		return 1;
	}
	const char *path = argv[argc - 1];
	char pub[4096];
	if (snprintf(pub, sizeof pub, "%s.pub", path) >= (int)sizeof pub) {
		fprintf(stderr, "contactd-keygen: %s: path too long\n", path);
		return 1;
	}
	if (sodium_init() < 0) {
		fprintf(stderr, "contactd-keygen: libsodium does not start\n");
		return 1;
	}
	unsigned char seed[32], pk[32], sk[64];
	randombytes_buf(seed, sizeof seed);
	crypto_sign_seed_keypair(pk, sk, seed);
	int rc = write_hex(path, seed, sizeof seed, 0600, force) || write_hex(pub, pk, sizeof pk, 0644, force);
	sodium_memzero(seed, sizeof seed);
	sodium_memzero(sk, sizeof sk);
	if (rc)
		return 1;
	printf("%s: signing key (lcm.sign_key, for contactd only)\n%s: public key (lcm.public_key, for supervisors)\n",
	       path, pub);
	return 0;
}
