#pragma once

// The WebSocket sender threads (outputs.ws_threads > 1): each owns an io_context and the client
// sockets assigned to it at accept (the least loaded thread). The pipeline thread hands a frame's
// shared text to a client through its thread's inbox: one mutex-guarded vector per thread and
// at most one posted drain at a time, so the hand-off copies a pointer, not the text. A drain
// gives each client at most one message per pass and posts the next pass behind the write
// completions it caused: a burst (the thread was not scheduled for a while) reaches a client one
// frame per write, as on the server thread, instead of overflowing its drop-oldest queue at once.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "server/net.hpp"
#include "server/ws_publisher.hpp"

namespace legik::server {

class SenderThread {
 public:
  SenderThread() = default;
  SenderThread(const SenderThread&) = delete;
  SenderThread& operator=(const SenderThread&) = delete;

  [[nodiscard]] asio::io_context& io() noexcept { return io_; }
  [[nodiscard]] bool is_current() noexcept { return io_.get_executor().running_in_this_thread(); }
  enum class Kind : std::uint8_t { Frame, Message, Reply };
  //! Any thread: `client->send(text, kind == Frame)` (or `send_reply(text)`) runs on this
  //! thread, in the order of the calls.
  void deliver(std::shared_ptr<WsClient> client, SharedText text, Kind kind);
  //! Sessions assigned to this thread and not yet destroyed (any thread).
  std::atomic<std::size_t> sessions{0};

 private:
  friend class SenderThreads;
  struct Delivery {
    std::shared_ptr<WsClient> client;
    SharedText text;
    Kind kind = Kind::Message;
  };
  void drain();

  asio::io_context io_{1};
  std::thread thread_;
  std::mutex mutex_;
  std::vector<Delivery> inbox_;     //!< guarded by mutex_
  std::vector<Delivery> draining_;  //!< this thread only (keeps its capacity)
  std::size_t next_ = 0;            //!< this thread only: the first of draining_ not delivered
  std::vector<const WsClient*> seen_;  //!< this thread only: the clients of the current pass
  bool drain_posted_ = false;       //!< guarded by mutex_; true until a drain finds nothing left
};

class SenderThreads {
 public:
  //! Starts `count` threads (count >= 1).
  explicit SenderThreads(std::size_t count);
  ~SenderThreads();
  SenderThreads(const SenderThreads&) = delete;
  SenderThreads& operator=(const SenderThreads&) = delete;

  //! The thread with the fewest sessions; counts one more session on it.
  [[nodiscard]] SenderThread& assign();
  //! Lets the threads finish their handlers and joins them (idempotent). Handlers still queued
  //! are destroyed with the io_contexts.
  void stop();
  [[nodiscard]] std::size_t size() const noexcept { return threads_.size(); }
  [[nodiscard]] std::vector<std::size_t> sessions() const;

 private:
  std::vector<std::unique_ptr<SenderThread>> threads_;
  std::vector<asio::executor_work_guard<asio::io_context::executor_type>> work_;
};

//! outputs.ws_threads resolved: 0 is one per core but the server thread's (cores - 1), and on
//! two cores or fewer 1 (the clients on the server thread).
[[nodiscard]] std::size_t ws_thread_count(std::size_t configured) noexcept;

}  // namespace legik::server
