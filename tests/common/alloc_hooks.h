/* Allocation counting for the real-time proofs under a sanitizer.
 *
 * The unit tests count allocations by interposing malloc and friends over
 * glibc's. AddressSanitizer and ThreadSanitizer bring an allocator of their
 * own, which such an interposer would bypass (and their free would then be
 * handed memory they never gave out). Built for `make check-sanitize`
 * (CD_TEST_SANITIZED), the tests count through the sanitizers' allocation
 * hooks instead, which see every malloc, calloc, realloc and operator new:
 *
 *   CD_TEST_ALLOC_HOOKS(n_alloc++, (void)0)
 *
 * installs hooks running the first statement on every allocation and the
 * second on every free, before main. */
#ifndef CONTACTD_TESTS_ALLOC_HOOKS_H
#define CONTACTD_TESTS_ALLOC_HOOKS_H
#ifdef CD_TEST_SANITIZED
#include <stddef.h>
#ifdef __cplusplus
extern "C"
#endif
int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void *, size_t),
                                              void (*free_hook)(const volatile void *));

#define CD_TEST_ALLOC_HOOKS(on_alloc, on_free)                                                      \
	static void cd_test_malloc_hook(const volatile void *p, size_t n)                           \
	{                                                                                           \
		(void)p, (void)n;                                                                   \
		on_alloc;                                                                           \
	}                                                                                           \
	static void cd_test_free_hook(const volatile void *p)                                       \
	{                                                                                           \
		if (p) {                                                                            \
			on_free;                                                                    \
		}                                                                                   \
	}                                                                                           \
	__attribute__((constructor)) static void cd_test_install_alloc_hooks(void)                  \
	{                                                                                           \
		__sanitizer_install_malloc_and_free_hooks(cd_test_malloc_hook, cd_test_free_hook); \
	}
#endif
#endif
