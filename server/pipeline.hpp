#pragma once

// Source frame -> solve -> FrameRecord -> publishers + metrics, on the io_context thread.
// Newest wins: a frame that arrives while an earlier one still waits to be solved replaces it
// (counted as dropped). A frame solved later than budget_us after it was received is published
// as degraded.

#include <cstdint>
#include <span>
#include <vector>

#include "server/frame_solver.hpp"
#include "server/metrics.hpp"
#include "server/net.hpp"
#include "server/source_frame.hpp"

namespace legik::server {

struct PipelineOptions {
  double budget_us = 1000.0;  //!< receive -> solved budget per frame
  //! Source axes -> output axes (`outputs.up`, output_axes.hpp), applied to every position.
  Mat3 output_rotation = Mat3::Identity();
};

class Pipeline {
 public:
  Pipeline(asio::io_context& io, FrameSolver& solver, Metrics& metrics, PipelineOptions options);

  void add_publisher(FramePublisher& p) { publishers_.push_back(&p); }
  //! Puts `now` where `old` was (same order); no-op when `old` is not a publisher.
  void replace_publisher(FramePublisher& old, FramePublisher& now) {
    for (FramePublisher*& p : publishers_) {
      if (p == &old) p = &now;
    }
  }
  //! Removes `p` (e.g. a recording that could not continue).
  void remove_publisher(FramePublisher& p) { std::erase(publishers_, &p); }
  //! Takes a frame from a source (copies its markers); solving is posted to the io_context.
  void on_frame(const SourceFrame& frame);
  //! Solves and publishes `frame` now (what the posted handler runs; tests call it directly).
  void process(const SourceFrame& frame);
  [[nodiscard]] const FrameRecord& last() const noexcept { return record_; }
  //! The solver's chains grew (a subject was added): sizes the frame's chains again and tells
  //! every publisher, before the next frame. Allocates.
  void on_stream_changed(const StreamInfo& info);
  //! No frame waits to be solved and every publisher would take the next one without dropping
  //! it for a consumer that keeps up (FramePublisher::ready_for_next): what a replay at speed max
  //! waits for before it hands over its next frame.
  [[nodiscard]] bool ready_for_next() const noexcept;

 private:
  void run_pending();
  void size_chains();

  asio::io_context& io_;
  FrameSolver& solver_;
  Metrics& metrics_;
  PipelineOptions options_;
  bool rotate_ = false;  //!< output_rotation is not the identity
  std::vector<FramePublisher*> publishers_;
  FrameRecord record_;
  std::uint64_t next_seq_ = 0;
  // The frame waiting to be solved (newest wins).
  std::vector<Marker> pending_markers_;
  SourceFrame pending_{};
  bool has_pending_ = false;
};

//! The status of a frame from its chains and whether it made the budget.
[[nodiscard]] FrameStatus frame_status(const std::vector<ChainFrame>& chains, bool over_budget) noexcept;
//! The same, where a subject (ChainInfo::subject of `infos`, one per chain) with every chain
//! missing inputs is absent and does not make the frame partial unless every subject is absent.
[[nodiscard]] FrameStatus frame_status(const std::vector<ChainFrame>& chains, std::span<const ChainInfo> infos,
                                       bool over_budget) noexcept;

}  // namespace legik::server
