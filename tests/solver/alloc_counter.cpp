#include "tests/solver/alloc_counter.hpp"

#include <cstdlib>
#include <new>

namespace {
thread_local bool g_armed = false;
thread_local std::size_t g_count = 0;

void* counted_alloc(std::size_t size) {
  if (g_armed) ++g_count;
  void* p = std::malloc(size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(std::size_t size) { return counted_alloc(size); }
void* operator new[](std::size_t size) { return counted_alloc(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace legik::test {

AllocCounter::AllocCounter() noexcept {
  g_count = 0;
  g_armed = true;
}
AllocCounter::~AllocCounter() { g_armed = false; }
std::size_t AllocCounter::count() const noexcept { return g_count; }

}  // namespace legik::test
