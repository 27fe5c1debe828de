#pragma once

// Counts heap allocations made by this thread while a scope is armed (the test executable that
// links alloc_counter.cpp replaces the global operator new).

#include <cstddef>

namespace legik::test {

//! Allocations seen since the last AllocCounter was armed on this thread.
class AllocCounter {
 public:
  AllocCounter() noexcept;
  ~AllocCounter();
  AllocCounter(const AllocCounter&) = delete;
  AllocCounter& operator=(const AllocCounter&) = delete;
  [[nodiscard]] std::size_t count() const noexcept;
};

}  // namespace legik::test
