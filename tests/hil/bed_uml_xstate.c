/* Preloaded into Debian's user-mode kernel (linux.uml) by scripts/can-env.sh
 * on hosts whose XSAVE area is larger than the buffer the user-mode kernel
 * saves it in. Without it the kernel panics at boot ("userspace - ptrace set
 * fp regs failed, errno = 14").
 *
 * Why: linux.uml saves and restores the FP/vector state of the processes it
 * runs with PTRACE_GETREGSET/PTRACE_SETREGSET(NT_X86_XSTATE) and a buffer of
 * fixed size (Debian's 6.1 build: 2696 bytes, up to and including PKRU). The
 * host kernel accepts a short read (truncated) but refuses, with EFAULT, any
 * XSTATE write whose size is not its full user XSAVE size (11008 bytes with
 * AMX's tile data).
 *
 * What it does: every short XSTATE read of a task is done at full size; the
 * short part goes to the caller and the whole image is kept in a slot keyed
 * by the caller's buffer address. linux.uml keeps one such buffer per task
 * (its register save area), and several tasks (the threads of one process)
 * share one host process, so the key must be the buffer, not the pid: the
 * state past the short part then stays each task's own. A short write is
 * widened with the slot of its buffer:
 *   - short part unchanged since that slot's read (a task switch, a fault,
 *     a syscall): the slot's image is written back as it was read, exact;
 *   - short part changed by linux.uml (a signal frame restored, a debugger's
 *     write, exec): the new short part with the slot's extended components
 *     (their xstate_bv bits included), as hardware keeps registers nothing
 *     wrote. A signal handler that itself changed extended state would leave
 *     it changed after sigreturn (the host kernel would restore it);
 *   - a buffer never read (a new task's first run): the extended components
 *     the host process holds at that moment (one extra full read); a new
 *     task's vector registers are caller-saved at fork/clone, so no program
 *     relies on them.
 * With Debian's buffer what lies past it is AMX state, which no process in
 * the user-mode kernel can enable; the per-task keeping matters for a build
 * with a shorter buffer (832 bytes, AVX only, leaves ZMM16-31 and the opmask
 * registers outside). CONTACTD_XSTATE_SHORT=N makes the shim treat only the
 * first N bytes of linux.uml's buffer as linux.uml's, which reproduces such a
 * build on this kernel; the bed's register test uses it (test_bed_xstate.sh).
 * CONTACTD_XSTATE_MODE=plain widens every write with the host process's
 * current state instead of the task's own (CONTACTD_XSTATE_PLAIN_WHILE=FILE:
 * only while FILE exists): wrong for threads, and there only so that test
 * can show it catches the difference.
 *
 * Everything else goes to glibc's ptrace unchanged. Memory comes from mmap;
 * nothing here blocks (a reentrant call, which linux.uml does not make, falls
 * back to plain widening). The cost is the full-size copy in the host kernel:
 * the same number of syscalls as without the shim, plus one read for a new
 * task.
 *
 * CONTACTD_XSTATE_STATS=FILE appends the counters to FILE when linux.uml
 * exits (the bed's tests read them). */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include <cpuid.h>
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/ptrace.h>
#include <sys/syscall.h>
#include <sys/uio.h>
#include <unistd.h>

#ifndef NT_X86_XSTATE
#define NT_X86_XSTATE 0x202
#endif

#define HDR_OFF 512             /* XSAVE header: xstate_bv at +0 */
#define MIN_SHORT (HDR_OFF + 64)
#define PROBE_MAX (64 * 1024)   /* larger than any XSAVE area so far */
#define NSLOTS 16384            /* power of two; far above live tasks */

struct slot {
	uintptr_t key;          /* the caller's buffer; 0 = free */
	uint64_t used;          /* last use, for eviction when full */
	size_t short_len;       /* length of the last short read */
	unsigned char img[];    /* full image as last read or written */
};

static long (*real_ptrace)(int, pid_t, void *, void *);
static size_t full_size;        /* 0 = not probed yet */
static size_t slot_size;
static unsigned char *slots;
static unsigned char *scratch;
static uint64_t clock_uses;
static int busy;
static int plain_mode;          /* CONTACTD_XSTATE_MODE=plain: the test's negative control */
static const char *plain_while;  /* CONTACTD_XSTATE_PLAIN_WHILE=FILE */
static size_t emulate_short;    /* CONTACTD_XSTATE_SHORT=N: 0 = off */
static size_t caller_len;       /* linux.uml's buffer, for the report */

static struct {
	unsigned long reads, writes, exact, changed, fresh, evicted, plain, passthrough;
} st;

static long sys_ptrace(long req, pid_t pid, void *addr, void *data)
{
	return syscall(SYS_ptrace, req, (long)pid, addr, data);
}

/* Bits of xstate_bv whose components do not lie wholly in the first len
 * bytes (standard, non-compacted layout: CPUID 0xD sub-leaf i gives size in
 * EAX and offset in EBX). x87 and SSE live in the legacy area. */
static uint64_t ext_mask(size_t len)
{
	static size_t cached_len;
	static uint64_t cached;
	if (len == cached_len)
		return cached;          /* CPUID traps in a VM: ask once */
	unsigned a, b, c, d;
	uint64_t m = 0;
	for (unsigned i = 2; i < 64; i++) {
		__cpuid_count(0xD, i, a, b, c, d);
		if (a == 0)
			continue;
		if ((c & 1) == 0 && (size_t)b + a > len)  /* ECX bit 0: supervisor */
			m |= 1ull << i;
	}
	cached_len = len;
	cached = m;
	return m;
}

static int setup(pid_t pid)
{
	real_ptrace = (long (*)(int, pid_t, void *, void *))dlsym(RTLD_NEXT, "ptrace");
	const char *mode = getenv("CONTACTD_XSTATE_MODE");
	plain_mode = mode && strcmp(mode, "plain") == 0;
	plain_while = getenv("CONTACTD_XSTATE_PLAIN_WHILE");
	if (plain_while && !*plain_while)
		plain_while = NULL;
	const char *sh = getenv("CONTACTD_XSTATE_SHORT");
	if (sh && atol(sh) >= MIN_SHORT)
		emulate_short = (size_t)atol(sh);
	scratch = mmap(NULL, PROBE_MAX, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
	if (scratch == MAP_FAILED)
		return -1;
	/* The host kernel reports its real regset size in iov_len. */
	struct iovec iov = { scratch, PROBE_MAX };
	if (sys_ptrace(PTRACE_GETREGSET, pid, (void *)NT_X86_XSTATE, &iov) < 0)
		return -1;
	full_size = iov.iov_len;
	slot_size = (sizeof(struct slot) + full_size + 63) & ~(size_t)63;
	slots = mmap(NULL, slot_size * NSLOTS, PROT_READ | PROT_WRITE,
		     MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
	return slots == MAP_FAILED ? -1 : 0;
}

static struct slot *slot_at(size_t i) { return (struct slot *)(slots + i * slot_size); }

/* The slot of key, or a new one (create != 0), or NULL. */
static struct slot *find(uintptr_t key, int create)
{
	size_t h = (size_t)((key >> 4) * 0x9E3779B97F4A7C15ull) & (NSLOTS - 1);
	for (size_t n = 0; n < NSLOTS; n++) {
		struct slot *s = slot_at((h + n) & (NSLOTS - 1));
		if (s->key == key) {
			s->used = ++clock_uses;
			return s;
		}
		if (s->key == 0) {
			if (!create)
				return NULL;
			s->key = key;
			s->used = ++clock_uses;
			s->short_len = 0;
			return s;
		}
	}
	if (!create)
		return NULL;
	/* Full: evict the least recently used buffer (a task long gone). This
	 * breaks the probe chains of no other key, since the slot stays taken. */
	struct slot *old = slot_at(0);
	for (size_t i = 1; i < NSLOTS; i++)
		if (slot_at(i)->used < old->used)
			old = slot_at(i);
	st.evicted++;
	old->key = key;
	old->used = ++clock_uses;
	old->short_len = 0;
	return old;
}

static void set_bv(unsigned char *img, uint64_t bv) { memcpy(img + HDR_OFF, &bv, 8); }
static uint64_t get_bv(const unsigned char *img)
{
	uint64_t bv;
	memcpy(&bv, img + HDR_OFF, 8);
	return bv;
}

/* len: how much of the caller's buffer is the caller's (see emulate_short). */
static long short_read(pid_t pid, struct iovec *iov, size_t len, int reentrant)
{
	struct slot *s = reentrant ? NULL : find((uintptr_t)iov->iov_base, 1);
	unsigned char *img = s ? s->img : scratch;
	struct iovec full = { img, full_size };
	long r = sys_ptrace(PTRACE_GETREGSET, pid, (void *)NT_X86_XSTATE, &full);
	if (r < 0)
		return r;
	memcpy(iov->iov_base, img, len);  /* iov_len stays: a truncated read */
	if (s)
		s->short_len = len;
	st.reads++;
	return r;
}

static long short_write(pid_t pid, struct iovec *iov, size_t len, int reentrant)
{
	uint64_t ext = ext_mask(len);
	struct slot *s = reentrant ? NULL : find((uintptr_t)iov->iov_base, 0);
	unsigned char *img;
	st.writes++;
	if (s && s->short_len == len && memcmp(s->img, iov->iov_base, len) == 0) {
		img = s->img;                           /* exact: as it was read */
		st.exact++;
	} else if (s && s->short_len != 0) {
		img = s->img;                           /* keep this task's extension */
		uint64_t bv = (get_bv(iov->iov_base) & ~ext) | (get_bv(img) & ext);
		memcpy(img, iov->iov_base, len);
		set_bv(img, bv);
		s->short_len = len;
		st.changed++;
	} else {
		/* A new task, or a reentrant call: the host process's extension. */
		img = s ? s->img : scratch;
		struct iovec full = { img, full_size };
		if (sys_ptrace(PTRACE_GETREGSET, pid, (void *)NT_X86_XSTATE, &full) < 0)
			return -1;
		uint64_t bv = (get_bv(iov->iov_base) & ~ext) | (get_bv(img) & ext);
		memcpy(img, iov->iov_base, len);
		set_bv(img, bv);
		if (s)
			s->short_len = len;
		if (reentrant)
			st.plain++;
		else
			st.fresh++;
	}
	struct iovec full = { img, full_size };
	return sys_ptrace(PTRACE_SETREGSET, pid, (void *)NT_X86_XSTATE, &full);
}

long ptrace(enum __ptrace_request request, ...)
{
	va_list ap;
	va_start(ap, request);
	pid_t pid = va_arg(ap, pid_t);
	void *addr = va_arg(ap, void *);
	void *data = va_arg(ap, void *);
	va_end(ap);

	if (!real_ptrace)
		real_ptrace = (long (*)(int, pid_t, void *, void *))dlsym(RTLD_NEXT, "ptrace");
	int xs = (request == PTRACE_GETREGSET || request == PTRACE_SETREGSET) &&
		 (uintptr_t)addr == NT_X86_XSTATE && data != NULL;
	if (xs && full_size == 0 && setup(pid) < 0)
		full_size = (size_t)-1;                 /* cannot help: pass through */
	struct iovec *iov = data;
	size_t len = xs ? iov->iov_len : 0;
	if (emulate_short && emulate_short < len)
		len = emulate_short;
	if (!xs || full_size == (size_t)-1 || len >= full_size || len < MIN_SHORT) {
		if (xs)
			st.passthrough++;
		return real_ptrace(request, pid, addr, data);
	}
	caller_len = iov->iov_len;
	int was_busy = busy;
	int reentrant = was_busy || plain_mode || (plain_while && access(plain_while, F_OK) == 0);
	busy = 1;
	long r = request == PTRACE_GETREGSET ? short_read(pid, iov, len, reentrant)
					     : short_write(pid, iov, len, reentrant);
	busy = was_busy;
	return r;
}

__attribute__((destructor)) static void report(void)
{
	const char *path = getenv("CONTACTD_XSTATE_STATS");
	if (!path || !*path || st.reads + st.writes == 0)
		return;     /* helper processes linux.uml forked report nothing */
	int fd = open(path, O_WRONLY | O_CREAT | O_APPEND, 0644);
	if (fd < 0)
		return;
	dprintf(fd, "caller_len=%zu short_len=%zu mode=%s ", caller_len,
		emulate_short ? emulate_short : caller_len, plain_mode ? "plain" : "per-task");
	dprintf(fd, "full_size=%zu reads=%lu writes=%lu exact=%lu changed=%lu fresh=%lu "
		"evicted=%lu plain=%lu passthrough=%lu\n", full_size == (size_t)-1 ? 0 : full_size,
		st.reads, st.writes, st.exact, st.changed, st.fresh, st.evicted, st.plain, st.passthrough);
	close(fd);
}
