#pragma once

// Source frame -> solve -> FrameRecord -> publishers + metrics, on the io_context thread, in
// the source's own handler: a frame is solved and published as it is handed over. (It used to be
// posted, so that a frame arriving before the post ran could replace it; on the one io thread
// that could not happen, and the post put a trip through the scheduler and its reactor poll
// between a frame's receipt and its solve: docs/benchmarks.md, session 10.) Sources drop frames
// themselves when they fall behind (the replay past kMaxLag). A frame solved later than
// budget_us after it was received is published as degraded.

#include <cstdint>
#include <span>
#include <vector>

#include "server/frame_solver.hpp"
#include "server/metrics.hpp"
#include "server/source_frame.hpp"

namespace legik::server {

struct PipelineOptions {
  double budget_us = 1000.0;  //!< receive -> solved budget per frame
  //! Source axes -> output axes (`outputs.up`, output_axes.hpp), applied to every position.
  Mat3 output_rotation = Mat3::Identity();
  //! How long before a frame is due its source calls warm() (0: never). See Pipeline::warm.
  double prewarm_us = kDefaultPrewarmUs;
};

class Pipeline {
 public:
  Pipeline(FrameSolver& solver, Metrics& metrics, PipelineOptions options);

  void add_publisher(FramePublisher& p) { publishers_.push_back(&p); }
  //! Puts `now` where `old` was (same order); no-op when `old` is not a publisher.
  void replace_publisher(FramePublisher& old, FramePublisher& now) {
    for (FramePublisher*& p : publishers_) {
      if (p == &old) p = &now;
    }
  }
  //! Removes `p` (e.g. a recording that could not continue).
  void remove_publisher(FramePublisher& p) { std::erase(publishers_, &p); }
  //! Takes a frame from a source, solves and publishes it (the markers are read during the call).
  void on_frame(const SourceFrame& frame);
  [[nodiscard]] const FrameRecord& last() const noexcept { return record_; }
  //! A dry run of the last frame through the solver (FrameSolver::warm) and the publishers'
  //! serialisation (FramePublisher::warm): nothing is published, counted or changed. A source
  //! calls it prewarm_us before its next frame is due, so that the frame meets warm caches: with
  //! frames 8 ms apart (120 Hz) the solve and the serialisation otherwise run from cold caches at
  //! 2-3 times their cost at 1000 Hz (docs/benchmarks.md, session 11). No-op before the first
  //! frame, and when the last frame's solve took more than kPrewarmMaxSolveShare of
  //! `period_us` (the dry run would cost as much again). Never allocates.
  void warm(double period_us) noexcept;
  //! The hook a source calls before each frame (empty when prewarm_us is 0).
  [[nodiscard]] Prewarm prewarm() {
    if (!(options_.prewarm_us > 0.0)) return {};
    return {[this](double period_us) { warm(period_us); }, options_.prewarm_us};
  }
  //! The solver's chains grew (a subject was added): sizes the frame's chains again and tells
  //! every publisher, before the next frame. Allocates.
  void on_stream_changed(const StreamInfo& info);
  //! Every publisher would take the next frame without dropping it for a consumer that keeps up (FramePublisher::ready_for_next): what a replay at speed max
  //! waits for before it hands over its next frame.
  [[nodiscard]] bool ready_for_next() const noexcept;

 private:
  void size_chains();

  FrameSolver& solver_;
  Metrics& metrics_;
  PipelineOptions options_;
  bool rotate_ = false;  //!< output_rotation is not the identity
  std::vector<FramePublisher*> publishers_;
  FrameRecord record_;
  std::vector<ChainFrame> warm_chains_;  //!< warm()'s scratch, sized like record_.chains
  std::vector<Marker> warm_markers_;     //!< the last frame's markers, for warm()
  std::uint64_t next_seq_ = 0;
};

//! The status of a frame from its chains and whether it made the budget.
[[nodiscard]] FrameStatus frame_status(const std::vector<ChainFrame>& chains, bool over_budget) noexcept;
//! The same, where a subject (ChainInfo::subject of `infos`, one per chain) with every chain
//! missing inputs is absent and does not make the frame partial unless every subject is absent.
[[nodiscard]] FrameStatus frame_status(const std::vector<ChainFrame>& chains, std::span<const ChainInfo> infos,
                                       bool over_budget) noexcept;

}  // namespace legik::server
