/* Stops one thread of a running process while its other threads run on: the
 * service test's stand-in for a real-time loop that hangs (a driver stuck in
 * a call, a livelock), which the unit's watchdog must catch although the
 * main thread is alive and could still ping.
 *
 *   stall-thread PID NAME SECONDS
 *
 * Finds the thread of PID named NAME (its comm), stops it with ptrace
 * (PTRACE_SEIZE, then PTRACE_INTERRUPT: only that thread stops), and keeps
 * it stopped for SECONDS or until the process is gone. A signal meant for it
 * meanwhile is passed on, so a fatal one (the watchdog's SIGABRT) still ends
 * the process as it would end a hung one. Prints "stalled TID at US" when
 * the thread is stopped (US: CLOCK_MONOTONIC in microseconds, the clock of
 * the journal's monotonic stamps, so the stall is timed in log time) and
 * "gone" or "released" at the end; exit 0, or 1 with a line why not. */
#include <dirent.h>
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ptrace.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static double now_s(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

static pid_t find_thread(pid_t pid, const char *name)
{
	char path[64];
	snprintf(path, sizeof path, "/proc/%d/task", (int)pid);
	DIR *d = opendir(path);
	if (!d)
		return -1;
	struct dirent *e;
	pid_t found = -1;
	while ((e = readdir(d)) && found < 0) {
		if (e->d_name[0] == '.')
			continue;
		char p[384], comm[64] = "";
		snprintf(p, sizeof p, "%s/%s/comm", path, e->d_name);
		FILE *f = fopen(p, "r");
		if (!f)
			continue;
		if (fgets(comm, sizeof comm, f))
			comm[strcspn(comm, "\n")] = 0;
		fclose(f);
		if (strcmp(comm, name) == 0)
			found = (pid_t)atoi(e->d_name);
	}
	closedir(d);
	return found;
}

int main(int argc, char **argv)
{
	if (argc != 4) {
		fprintf(stderr, "usage: stall-thread PID NAME SECONDS\n");
		return 2;
	}
	pid_t pid = (pid_t)atoi(argv[1]);
	double secs = atof(argv[3]);
	pid_t tid = find_thread(pid, argv[2]);
	if (tid <= 0) {
		fprintf(stderr, "stall-thread: process %s has no thread named '%s'\n", argv[1], argv[2]);
		return 1;
	}
	if (ptrace(PTRACE_SEIZE, tid, 0, 0) != 0 || ptrace(PTRACE_INTERRUPT, tid, 0, 0) != 0) {
		fprintf(stderr, "stall-thread: cannot stop thread %d: %s\n", (int)tid, strerror(errno));
		return 1;
	}
	int st;
	if (waitpid(tid, &st, __WALL) != tid || !WIFSTOPPED(st)) {
		fprintf(stderr, "stall-thread: thread %d did not stop\n", (int)tid);
		return 1;
	}
	struct timespec t0;
	clock_gettime(CLOCK_MONOTONIC, &t0);
	printf("stalled %d at %lld\n", (int)tid, (long long)t0.tv_sec * 1000000 + t0.tv_nsec / 1000);
	fflush(stdout);
	double end = now_s() + secs;
	while (now_s() < end) {
		pid_t r = waitpid(tid, &st, __WALL | WNOHANG);
		if (r == tid && (WIFEXITED(st) || WIFSIGNALED(st))) {
			printf("gone\n");
			return 0;
		}
		if (r == tid && WIFSTOPPED(st) && (st >> 16) == 0) {
			/* A signal for the stopped thread: deliver it as a hung thread would
			 * take it (the process' handlers and default actions apply). */
			ptrace(PTRACE_CONT, tid, 0, (void *)(long)WSTOPSIG(st));
		} else if (r < 0 && errno == ECHILD) {
			printf("gone\n");
			return 0;
		}
		struct timespec ts = { 0, 20 * 1000 * 1000 };
		nanosleep(&ts, NULL);
	}
	ptrace(PTRACE_DETACH, tid, 0, 0);
	printf("released\n");
	return 0;
}
