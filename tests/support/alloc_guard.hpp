#pragma once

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
};

}  // namespace legik::test
