#include "tests/support/alloc_guard.hpp"

#include <cstdlib>
#include <new>

namespace {
thread_local std::size_t g_allocations = 0;
thread_local int g_active = 0;

void* counted_alloc(std::size_t n) {
  if (g_active > 0) ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc{};
}
}  // namespace

void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace legik::test {

AllocGuard::AllocGuard() noexcept : start_(g_allocations) { ++g_active; }
AllocGuard::~AllocGuard() { --g_active; }
std::size_t AllocGuard::count() const noexcept { return g_allocations - start_; }

}  // namespace legik::test
