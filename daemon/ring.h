/* Lock-free single-producer/single-consumer ring of fixed-size records.
 *
 * Each ring has one producer thread and one consumer thread. The daemon has
 * four: records and events go from the real-time loop to the LCM thread,
 * commands from the LCM thread to the loop, and tare results from the loop
 * back to the LCM thread (daemon/loop.h).
 * Storage is allocated once by cdd_ring_init(); push and pop never allocate, lock,
 * block or make system calls. Indices are free-running 64-bit counters published
 * with release stores and read with acquire loads, so a record's bytes are complete
 * before the consumer can see its index.
 */
#ifndef CONTACTD_DAEMON_RING_H
#define CONTACTD_DAEMON_RING_H

#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>

typedef struct {
	/* Producer-owned cache line. */
	_Alignas(64) _Atomic uint64_t head;   /* records written (next slot to write) */
	uint64_t drops;                       /* pushes refused because the ring was full */
	/* Consumer-owned cache line. */
	_Alignas(64) _Atomic uint64_t tail;   /* records consumed (next slot to read) */
	_Alignas(64) _Atomic uint64_t drops_pub; /* drops, readable from any thread */
	unsigned char *slots;
	size_t rec_size;                      /* bytes per record */
	size_t stride;                        /* rec_size rounded up to 64 bytes */
	uint64_t mask;                        /* capacity - 1 */
} cdd_ring;

/* Allocates capacity records of rec_size bytes each (capacity: a power of two >= 2)
 * and touches every page so no page fault happens on the real-time path.
 * Returns 0, -EINVAL for a bad capacity or size, -ENOMEM. Not real-time safe. */
int cdd_ring_init(cdd_ring *r, size_t capacity, size_t rec_size);

/* Frees the storage; the ring must no longer be used by either thread. */
void cdd_ring_free(cdd_ring *r);

/* Producer only. Copies rec (rec_size bytes) into the ring. Returns 0, or -ENOSPC
 * when the ring is full: the record is dropped and counted. Real-time safe. */
int cdd_ring_push(cdd_ring *r, const void *rec);

/* Producer only. Returns a pointer to the next free slot to fill in place, or NULL
 * when full (nothing is counted: call cdd_ring_drop() if the record is given up).
 * Complete the record, then call cdd_ring_commit(). Real-time safe. */
void *cdd_ring_reserve(cdd_ring *r);
void cdd_ring_commit(cdd_ring *r);
void cdd_ring_drop(cdd_ring *r);

/* Consumer only. Returns a pointer to the oldest unread record, or NULL when empty.
 * The record stays valid until cdd_ring_release(). */
const void *cdd_ring_peek(cdd_ring *r);
void cdd_ring_release(cdd_ring *r);

/* Consumer only. Copies the oldest record into out and releases it. Returns 0, or
 * -EAGAIN when the ring is empty. */
int cdd_ring_pop(cdd_ring *r, void *out);

/* Any thread. Records currently queued (a snapshot), the capacity, and the number of
 * records dropped so far. */
size_t cdd_ring_count(const cdd_ring *r);
size_t cdd_ring_capacity(const cdd_ring *r);
uint64_t cdd_ring_drops(const cdd_ring *r);

#endif
