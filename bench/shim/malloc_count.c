/* LD_PRELOAD malloc counter for the FMU benchmarks.
 *
 * Counts every malloc, calloc, realloc, posix_memalign, aligned_alloc, memalign and valloc
 * of the process (the FMUs' Rust code allocates through the system malloc, so their
 * allocations are seen here, unlike with a #[global_allocator] of the host) and forwards to
 * glibc's __libc_* implementations. The host reads the count through
 * dlsym(RTLD_DEFAULT, "bench_malloc_count").
 *
 * Build: cc -O2 -shared -fPIC -o libmalloc_count.so malloc_count.c
 */
#define _GNU_SOURCE
#include <stddef.h>
#include <stdint.h>
#include <errno.h>

extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void *__libc_memalign(size_t, size_t);
extern void __libc_free(void *);

static volatile uint64_t count;

static inline void bump(void) { __atomic_fetch_add(&count, 1, __ATOMIC_RELAXED); }

uint64_t bench_malloc_count(void) { return __atomic_load_n(&count, __ATOMIC_RELAXED); }

void *malloc(size_t n) { bump(); return __libc_malloc(n); }
void *calloc(size_t a, size_t b) { bump(); return __libc_calloc(a, b); }
void *realloc(void *p, size_t n) { bump(); return __libc_realloc(p, n); }
void free(void *p) { __libc_free(p); }
void *memalign(size_t al, size_t n) { bump(); return __libc_memalign(al, n); }
void *aligned_alloc(size_t al, size_t n) { bump(); return __libc_memalign(al, n); }
void *valloc(size_t n) { bump(); return __libc_memalign(4096, n); }
int posix_memalign(void **out, size_t al, size_t n) {
    bump();
    void *p = __libc_memalign(al, n);
    if (!p) return ENOMEM;
    *out = p;
    return 0;
}
