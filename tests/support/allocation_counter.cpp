// Replaces glibc's malloc family (and so every operator new, which calls malloc) with
// counting wrappers. Counting malloc, not only operator new, matters: Eigen's dynamic
// matrices allocate through malloc directly and would slip past an operator-new counter.
//
// Under AddressSanitizer, which owns malloc and free, a malloc defined here would hand the
// sanitizer's free() blocks it never allocated; there the count comes from the sanitizer
// allocator's hook instead, which every malloc, calloc, realloc, memalign and operator new calls.
#include "allocation_counter.hpp"

#include <cerrno>
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__)
// From the sanitizer runtime (declared in LLVM's sanitizer/allocator_interface.h, which GCC does
// not install).
using MallocHook = void (*)(const volatile void*, std::size_t);
using FreeHook = void (*)(const volatile void*);
extern "C" int __sanitizer_install_malloc_and_free_hooks(MallocHook, FreeHook);
#else
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
}
#endif

namespace {
// Per thread, so GoogleTest's or the OS's other threads never disturb a measurement.
thread_local std::size_t allocations = 0;
}  // namespace

namespace hoclbf::testing {
std::size_t thread_allocation_count() noexcept {
  return allocations;
}
}  // namespace hoclbf::testing

#if defined(__SANITIZE_ADDRESS__)
namespace {
void count_allocation(const volatile void*, std::size_t) {
  ++allocations;
}
void ignore_free(const volatile void*) {}
// Installed during static initialisation, before any test runs.
[[maybe_unused]] const int hooks_installed =
    __sanitizer_install_malloc_and_free_hooks(count_allocation, ignore_free);
}  // namespace
#else
extern "C" {
void* malloc(std::size_t n) {
  ++allocations;
  return __libc_malloc(n);
}
void* calloc(std::size_t count, std::size_t size) {
  ++allocations;
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t n) {
  ++allocations;
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) {
  ++allocations;
  return __libc_memalign(alignment, n);
}
void* memalign(std::size_t alignment, std::size_t n) {
  ++allocations;
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  ++allocations;
  *out = __libc_memalign(alignment, n);
  return *out ? 0 : ENOMEM;
}
}
#endif
