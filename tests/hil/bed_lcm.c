/* Test-bed check for LCM: a subscriber in one process receives what a
 * publisher in another sends, over the environment's loopback multicast.
 *
 *   bed_lcm sub CHANNEL N   wait (10 s at most) for N distinct messages, print them
 *   bed_lcm pub CHANNEL N   publish messages "msg-0".."msg-(N-1)", 50 ms apart
 *
 * The URL comes from LCM_DEFAULT_URL (the harness sets ttl=0). */
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static int seen_mask, wanted;

static void on_msg(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
	(void)user;
	/* What liblcm hands on when a datagram lies about its lengths
	 * (tests/hil/daemon_security.py wire shows it). */
	if (rbuf->data_size > 65536)
		fprintf(stderr, "bed_lcm: %s: data_size %u\n", channel, rbuf->data_size);
	char text[64];
	int n = rbuf->data_size < (int)sizeof text - 1 ? (int)rbuf->data_size : (int)sizeof text - 1;
	memcpy(text, rbuf->data, (size_t)n);
	text[n] = 0;
	int k;
	if (sscanf(text, "msg-%d", &k) == 1 && k >= 0 && k < wanted && !(seen_mask & (1 << k))) {
		seen_mask |= 1 << k;
		printf("%s %s\n", channel, text);
	}
}

int main(int argc, char **argv)
{
	if (argc != 4 || (strcmp(argv[1], "sub") && strcmp(argv[1], "pub"))) {
		fprintf(stderr, "usage: bed_lcm sub|pub CHANNEL N\n");
		return 2;
	}
	setvbuf(stdout, NULL, _IOLBF, 0);
	int n = atoi(argv[3]);
	if (n < 1 || n > 30) {
		fprintf(stderr, "bed_lcm: N must be 1..30\n");
		return 2;
	}
	lcm_t *lcm = lcm_create(NULL);
	if (!lcm) {
		fprintf(stderr, "bed_lcm: lcm_create failed (multicast on loopback?)\n");
		return 1;
	}
	int rc = 0;
	if (!strcmp(argv[1], "pub")) {
		for (int k = 0; k < n; k++) {
			char text[32];
			int len = snprintf(text, sizeof text, "msg-%d", k);
			if (lcm_publish(lcm, argv[2], text, (unsigned)len) < 0) {
				fprintf(stderr, "bed_lcm: publish failed\n");
				rc = 1;
				break;
			}
			usleep(50000);
		}
	} else {
		wanted = n;
		lcm_subscribe(lcm, argv[2], on_msg, NULL);
		fprintf(stderr, "bed_lcm: ready\n");
		time_t end = time(NULL) + 10;
		while (seen_mask != (1 << n) - 1 && time(NULL) < end)
			lcm_handle_timeout(lcm, 200);
		if (seen_mask != (1 << n) - 1) {
			fprintf(stderr, "bed_lcm: received mask %#x of %d messages\n", seen_mask, n);
			rc = 1;
		}
	}
	lcm_destroy(lcm);
	return rc;
}
