#pragma once

// The registry of WebSocket clients: serializes each frame once per distinct subscription and
// hands the same immutable text to every client that wants it. io_context thread only (a client
// with its own sender thread, ws_senders.hpp, takes the text there).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "server/metrics.hpp"
#include "server/result_json.hpp"
#include "server/source_frame.hpp"
#include "server/stream_types.hpp"
#include "server/subscription.hpp"

namespace legik::server {

using SharedText = std::shared_ptr<const std::string>;

//! A replay at speed max (replay_source.hpp) waits for a client whose frame queue is full while
//! its write in flight is younger than this; a write older than this means the client stopped
//! reading, and it drops frames (as in real time) instead of holding the replay back.
inline constexpr std::chrono::steady_clock::duration kReplayStallTimeout = std::chrono::seconds(2);

//! One connected client as the publisher sees it (ws_session.cpp implements it).
class WsClient {
 public:
  virtual ~WsClient() = default;
  //! Queues a message. Frames go through the bounded drop-oldest queue; other messages
  //! (hello, subscribed, error, stats) are never dropped.
  virtual void send(SharedText text, bool is_frame) = 0;
  //! Queues the reply to the client's request (never dropped), after what was sent before it.
  virtual void send_reply(SharedText text) { send(std::move(text), false); }
  //! Closes with 1001 (going away) after the write in flight.
  virtual void close_going_away() = 0;
  [[nodiscard]] virtual const Subscription& subscription() const noexcept = 0;
  [[nodiscard]] virtual ClientStats stats() const noexcept = 0;
  //! True when one more frame now would drop one for a client that is still reading: its frame
  //! queue is full and its write in flight started less than kReplayStallTimeout before `now`.
  [[nodiscard]] virtual bool holds_back(std::chrono::steady_clock::time_point now) const noexcept {
    (void)now;
    return false;
  }
};

//! Reuses message strings whose every holder has let go, so steady-state publishing does not
//! allocate a new string per frame.
class MessagePool {
 public:
  [[nodiscard]] SharedText make(std::string_view text);
  [[nodiscard]] std::size_t size() const noexcept { return pool_.size(); }

 private:
  std::vector<std::shared_ptr<std::string>> pool_;
};

class WsPublisher final : public FramePublisher {
 public:
  WsPublisher(const StreamInfo& info, Metrics& metrics) : info_(info), metrics_(metrics) {}

  void add(std::shared_ptr<WsClient> client);
  void remove(const WsClient* client) noexcept;
  //! Sends `frame` to every client whose subscription wants its seq.
  void publish(const FrameRecord& frame) override;
  //! Serialises `frame` for the first client's subscription into the writer's buffer.
  void warm(const FrameRecord& frame) noexcept override;
  //! No client holds back (WsClient::holds_back).
  [[nodiscard]] bool ready_for_next() const noexcept override;
  //! The once-a-second `stats` message to the clients that asked for it.
  void send_stats();
  //! Sends `text` to every client (never dropped): stream announcements such as `subjects`.
  void broadcast(const SharedText& text);
  //! Closes every client with 1001 and forgets them.
  void close_all();
  [[nodiscard]] std::size_t client_count() const noexcept { return clients_.size(); }
  [[nodiscard]] std::vector<ClientStats> client_stats() const;
  //! Whether the clients write on the io thread, so that publish() can time the frame's first
  //! send (Metrics::first_send_us); false with sender threads.
  void set_writes_inline(bool on) noexcept { writes_inline_ = on; }

 private:
  const StreamInfo& info_;
  Metrics& metrics_;
  std::vector<std::shared_ptr<WsClient>> clients_;
  FrameWriter writer_;
  MessagePool pool_;
  std::vector<std::pair<Subscription, SharedText>> groups_;  //!< this frame's texts
  bool writes_inline_ = true;
};

}  // namespace legik::server
