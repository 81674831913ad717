/* SPSC ring: see ring.h. */
#include "daemon/ring.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

int cdd_ring_init(cdd_ring *r, size_t capacity, size_t rec_size)
{
	memset(r, 0, sizeof(*r));
	if (capacity < 2 || (capacity & (capacity - 1)) != 0 || rec_size == 0)
		return -EINVAL;
	if (rec_size > SIZE_MAX / 2 || capacity > SIZE_MAX / ((rec_size + 63) & ~(size_t)63))
		return -EINVAL;
	/* 64-byte slots so neighbouring records never share a cache line. */
	size_t stride = (rec_size + 63) & ~(size_t)63;
	void *p = NULL;
	if (posix_memalign(&p, 64, capacity * stride) != 0)
		return -ENOMEM;
	memset(p, 0, capacity * stride);   /* prefault */
	r->slots = p;
	r->rec_size = rec_size;
	r->stride = stride;
	r->mask = capacity - 1;
	atomic_init(&r->head, 0);
	atomic_init(&r->tail, 0);
	atomic_init(&r->drops_pub, 0);
	return 0;
}

void cdd_ring_free(cdd_ring *r)
{
	free(r->slots);
	r->slots = NULL;
}

void *cdd_ring_reserve(cdd_ring *r)
{
	uint64_t head = atomic_load_explicit(&r->head, memory_order_relaxed);
	uint64_t tail = atomic_load_explicit(&r->tail, memory_order_acquire);
	if (head - tail > r->mask)
		return NULL;
	return r->slots + (head & r->mask) * r->stride;
}

void cdd_ring_commit(cdd_ring *r)
{
	uint64_t head = atomic_load_explicit(&r->head, memory_order_relaxed);
	atomic_store_explicit(&r->head, head + 1, memory_order_release);
}

void cdd_ring_drop(cdd_ring *r)
{
	r->drops++;
	atomic_store_explicit(&r->drops_pub, r->drops, memory_order_relaxed);
}

int cdd_ring_push(cdd_ring *r, const void *rec)
{
	void *slot = cdd_ring_reserve(r);
	if (!slot) {
		cdd_ring_drop(r);
		return -ENOSPC;
	}
	memcpy(slot, rec, r->rec_size);
	cdd_ring_commit(r);
	return 0;
}

const void *cdd_ring_peek(cdd_ring *r)
{
	uint64_t tail = atomic_load_explicit(&r->tail, memory_order_relaxed);
	uint64_t head = atomic_load_explicit(&r->head, memory_order_acquire);
	if (head == tail)
		return NULL;
	return r->slots + (tail & r->mask) * r->stride;
}

void cdd_ring_release(cdd_ring *r)
{
	uint64_t tail = atomic_load_explicit(&r->tail, memory_order_relaxed);
	atomic_store_explicit(&r->tail, tail + 1, memory_order_release);
}

int cdd_ring_pop(cdd_ring *r, void *out)
{
	const void *rec = cdd_ring_peek(r);
	if (!rec)
		return -EAGAIN;
	memcpy(out, rec, r->rec_size);
	cdd_ring_release(r);
	return 0;
}

size_t cdd_ring_count(const cdd_ring *r)
{
	uint64_t head = atomic_load_explicit(&((cdd_ring *)r)->head, memory_order_acquire);
	uint64_t tail = atomic_load_explicit(&((cdd_ring *)r)->tail, memory_order_acquire);
	return (size_t)(head - tail);
}

size_t cdd_ring_capacity(const cdd_ring *r)
{
	return (size_t)r->mask + 1;
}

uint64_t cdd_ring_drops(const cdd_ring *r)
{
	return atomic_load_explicit(&((cdd_ring *)r)->drops_pub, memory_order_relaxed);
}
