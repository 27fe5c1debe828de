#pragma once

// The bounded hand-off between the pipeline (io_context thread, one producer) and the NATS
// sender thread (one consumer): a fixed ring of preallocated byte slots. push() copies a
// message into the next free slot or, when every slot is taken (the broker is slow or away),
// drops it and counts the drop; it never blocks and never allocates. The consumer takes the
// oldest slot, sends it and releases it.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <vector>

namespace legik::server {

class NatsHandoff {
 public:
  //! `slots` messages of at most `slot_bytes` bytes each, allocated here once.
  NatsHandoff(std::size_t slots, std::size_t slot_bytes)
      : slot_bytes_(slot_bytes), data_(slots * slot_bytes), sizes_(slots) {}

  //! Producer: copies `message`; false (counted in dropped()) when the ring is full or the
  //! message is longer than a slot.
  bool push(std::string_view message) noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (message.size() > slot_bytes_ || head - tail_.load(std::memory_order_acquire) >= sizes_.size()) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    const std::size_t i = head % sizes_.size();
    std::memcpy(data_.data() + i * slot_bytes_, message.data(), message.size());
    sizes_[i] = message.size();
    head_.store(head + 1, std::memory_order_release);
    wake();
    return true;
  }
  //! Consumer: the oldest message, or an empty view when there is none. Valid until pop().
  [[nodiscard]] std::string_view front() const noexcept {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return {};
    const std::size_t i = tail % sizes_.size();
    return {data_.data() + i * slot_bytes_, sizes_[i]};
  }
  //! Consumer: releases the slot front() returned.
  void pop() noexcept { tail_.store(tail_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }
  //! Consumer: waits until something was pushed or wake() was called since `seen` = wakes().
  void wait(std::uint32_t seen) const noexcept { wakes_.wait(seen, std::memory_order_acquire); }
  [[nodiscard]] std::uint32_t wakes() const noexcept { return wakes_.load(std::memory_order_acquire); }
  //! Wakes the consumer (a push does; so does a stop or a rare control message).
  void wake() noexcept {
    wakes_.fetch_add(1, std::memory_order_release);
    wakes_.notify_one();
  }

  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::size_t queued() const noexcept {
    return static_cast<std::size_t>(head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire));
  }
  [[nodiscard]] std::size_t capacity() const noexcept { return sizes_.size(); }
  [[nodiscard]] std::size_t slot_bytes() const noexcept { return slot_bytes_; }

 private:
  std::size_t slot_bytes_;
  std::vector<char> data_;
  std::vector<std::size_t> sizes_;
  std::atomic<std::uint64_t> head_{0};  //!< next slot the producer writes
  std::atomic<std::uint64_t> tail_{0};  //!< oldest slot the consumer has not released
  std::atomic<std::uint64_t> dropped_{0};
  mutable std::atomic<std::uint32_t> wakes_{0};
};

}  // namespace legik::server
