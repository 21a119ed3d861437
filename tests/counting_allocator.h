// A counting heap for the allocation tests: include it in exactly one
// translation unit of a test program of its own (it replaces the global
// operator new and delete). It counts every operator new and, on glibc
// outside AddressSanitizer, every malloc, calloc and realloc too: Eigen's
// dynamic-size matrices allocate with std::malloc (Eigen/src/Core/util/Memory.h),
// which a counting operator new alone does not see. Under ASan the sanitizer
// owns malloc, so only operator new is counted there (kCountsMalloc is false)
// and the tests that need malloc counted skip themselves.
#ifndef SCARATUNE_TESTS_COUNTING_ALLOCATOR_H_
#define SCARATUNE_TESTS_COUNTING_ALLOCATOR_H_

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

#include <Eigen/Core>
#include <gtest/gtest.h>

#if defined(__SANITIZE_ADDRESS__)
#define SCARATUNE_COUNTS_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SCARATUNE_COUNTS_MALLOC 0
#endif
#endif
#if !defined(SCARATUNE_COUNTS_MALLOC)
#if defined(__GLIBC__)
#define SCARATUNE_COUNTS_MALLOC 1
#else
#define SCARATUNE_COUNTS_MALLOC 0
#endif
#endif

namespace counting_allocator {

inline std::atomic<long> g_allocations{0};
inline std::atomic<bool> g_counting{false};

// Whether malloc, calloc and realloc are counted in this build.
constexpr bool kCountsMalloc = SCARATUNE_COUNTS_MALLOC != 0;

inline void Count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}

// Counts the heap blocks taken while it lives.
class Counting {
 public:
  Counting() {
    g_allocations = 0;
    g_counting = true;
  }
  ~Counting() { g_counting = false; }
  Counting(const Counting&) = delete;
  Counting& operator=(const Counting&) = delete;
  long count() const { return g_allocations.load(); }
};

// The counter's own checks: the blocks it counts of one operator new and of one
// Eigen vector (std::malloc inside Eigen).
inline long CountedNew() {
  Counting c;
  int* volatile p = new int(3);  // through a volatile pointer, or the pair may be elided (it is at -O1)
  delete p;
  return c.count();
}
inline long CountedEigenVector() {
  Counting c;
  Eigen::VectorXd v = Eigen::VectorXd::Zero(100);
  v(0) = 1.0;
  return v.sum() == 1.0 ? c.count() : -1;
}

}  // namespace counting_allocator

// Suite.CounterSeesAllocations and Suite.CounterSeesEigenAllocations, in each
// program that includes this header: a count of zero elsewhere in the program
// means nothing unless the counter sees these (the second is skipped where the
// sanitizer owns malloc).
#define SCARATUNE_COUNTER_SELF_TESTS(Suite)                                                           \
  TEST(Suite, CounterSeesAllocations) { EXPECT_EQ(counting_allocator::CountedNew(), 1); }            \
  TEST(Suite, CounterSeesEigenAllocations) {                                                          \
    if (!counting_allocator::kCountsMalloc) GTEST_SKIP() << "malloc belongs to the sanitizer in this build"; \
    EXPECT_EQ(counting_allocator::CountedEigenVector(), 1);                                           \
  }

#if SCARATUNE_COUNTS_MALLOC
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
}
// glibc's free releases what these return.
extern "C" void* malloc(std::size_t size) noexcept {
  counting_allocator::Count();
  return __libc_malloc(size);
}
extern "C" void* calloc(std::size_t n, std::size_t size) noexcept {
  counting_allocator::Count();
  return __libc_calloc(n, size);
}
extern "C" void* realloc(void* p, std::size_t size) noexcept {
  counting_allocator::Count();
  return __libc_realloc(p, size);
}
#endif

namespace counting_allocator {
// One count per operator new, whichever heap serves it.
inline void* Allocate(std::size_t size, std::size_t alignment) {
  Count();
  if (size == 0) size = 1;
  void* p = nullptr;
#if SCARATUNE_COUNTS_MALLOC
  p = alignment <= alignof(std::max_align_t) ? __libc_malloc(size) : __libc_memalign(alignment, size);
#else
  if (alignment <= alignof(std::max_align_t)) {
    p = std::malloc(size);
  } else if (posix_memalign(&p, alignment, size) != 0) {
    p = nullptr;
  }
#endif
  if (!p) throw std::bad_alloc();
  return p;
}
inline void* AllocateNoThrow(std::size_t size) noexcept {
  try {
    return Allocate(size, 0);
  } catch (...) {
    return nullptr;
  }
}
}  // namespace counting_allocator

void* operator new(std::size_t size) { return counting_allocator::Allocate(size, 0); }
void* operator new[](std::size_t size) { return counting_allocator::Allocate(size, 0); }
void* operator new(std::size_t size, std::align_val_t a) {
  return counting_allocator::Allocate(size, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t size, std::align_val_t a) {
  return counting_allocator::Allocate(size, static_cast<std::size_t>(a));
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return counting_allocator::AllocateNoThrow(size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return counting_allocator::AllocateNoThrow(size);
}
// Every form of new above returns memory that free releases (GCC cannot see that).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

#endif  // SCARATUNE_TESTS_COUNTING_ALLOCATOR_H_
