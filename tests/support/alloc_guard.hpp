#pragma once

// A counting global operator new for tests: link support/alloc_guard.cpp into a test executable
// and wrap the code that must not allocate in an AllocGuard.

#include <cstddef>

namespace legik::test {

//! Counts calls of the global operator new (every form) while armed. Linking alloc_guard.cpp
//! replaces the global operators for the whole test executable.
class AllocGuard {
 public:
  AllocGuard() noexcept;   //!< arms the counter (and Eigen's malloc check when compiled in)
  ~AllocGuard() noexcept;  //!< disarms
  AllocGuard(const AllocGuard&) = delete;
  AllocGuard& operator=(const AllocGuard&) = delete;
  //! Allocations counted since construction.
  [[nodiscard]] std::size_t count() const noexcept;
//! Counts heap allocations made on this thread while it is alive.
class AllocGuard {
 public:
  AllocGuard() noexcept;
  ~AllocGuard();
  AllocGuard(const AllocGuard&) = delete;
  AllocGuard& operator=(const AllocGuard&) = delete;
  //! Allocations since construction.
  [[nodiscard]] std::size_t count() const noexcept;

 private:
  std::size_t start_;
};

}  // namespace legik::test
