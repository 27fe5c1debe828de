#include "server/pipeline.hpp"

#include <algorithm>
#include <chrono>

#include "server/output_axes.hpp"

namespace legik::server {

FrameStatus frame_status(const std::vector<ChainFrame>& chains, bool over_budget) noexcept {
  return frame_status(chains, {}, over_budget);
}

// A subject none of whose chains has inputs is absent (it left the volume, or has not come in):
// it does not make the frames of the others partial. With one subject, or when every subject is
// absent, the count is over every chain as before.
FrameStatus frame_status(const std::vector<ChainFrame>& chains, std::span<const ChainInfo> infos,
                         bool over_budget) noexcept {
  std::size_t missing = 0;
  std::size_t absent = 0;  // chains of absent subjects
  bool degraded = over_budget;
  for (std::size_t c = 0; c < chains.size();) {
    // The run of chains of one subject (chains are contiguous per subject).
    std::size_t end = c + 1;
    while (end < chains.size() && end < infos.size() && infos[end].subject == infos[c].subject) ++end;
    if (infos.size() < chains.size()) end = chains.size();
    std::size_t run_missing = 0;
    for (std::size_t k = c; k < end; ++k) {
      if (chains[k].status == SolveStatus::InvalidInput) ++run_missing;
      if (chains[k].status == SolveStatus::Degraded) degraded = true;
    }
    missing += run_missing;
    if (run_missing == end - c) absent += run_missing;
    c = end;
  }
  if (!chains.empty() && missing == chains.size()) return FrameStatus::Invalid;
  if (missing > absent) return FrameStatus::Partial;
  return degraded ? FrameStatus::Degraded : FrameStatus::Ok;
}

Pipeline::Pipeline(FrameSolver& solver, Metrics& metrics, PipelineOptions options)
    : solver_(solver), metrics_(metrics), options_(options),
      rotate_(!options.output_rotation.isIdentity()) {
  size_chains();
}

void Pipeline::size_chains() {
  record_.chains.resize(solver_.chains().size());
  for (std::size_t c = 0; c < record_.chains.size(); ++c) {
    record_.chains[c].joint_count = solver_.chains()[c].joints.size();
  }
  warm_chains_ = record_.chains;
}

void Pipeline::warm(double period_us) noexcept {
  if (next_seq_ == 0 || options_.prewarm_us <= 0.0) return;
  if (!(record_.solve_us <= kPrewarmMaxSolveShare * period_us)) return;
  solver_.warm(warm_markers_, warm_chains_);
  for (FramePublisher* p : publishers_) p->warm(record_);
}

void Pipeline::on_stream_changed(const StreamInfo& info) {
  size_chains();
  for (FramePublisher* p : publishers_) p->on_stream_changed(info);
}

bool Pipeline::ready_for_next() const noexcept {
  return std::all_of(publishers_.begin(), publishers_.end(),
                     [](const FramePublisher* p) { return p->ready_for_next(); });
}

void Pipeline::on_frame(const SourceFrame& frame) {
  ++metrics_.counters.frames_in;
  if (frame.discontinuity) solver_.reset();
  const auto t0 = std::chrono::steady_clock::now();
  solver_.solve(frame.markers, record_.chains);
  if (rotate_) rotate_positions(options_.output_rotation, record_.chains);
  for (ChainFrame& c : record_.chains) fill_segment_orientations(c);
  const auto t1 = std::chrono::steady_clock::now();
  ++metrics_.counters.frames_solved;
  record_.t.capture_ns = frame.capture_ns;
  record_.t.rx_ns = frame.rx_ns;
  record_.t.solved_ns = realtime_ns();
  record_.solve_us = std::chrono::duration<double, std::micro>(t1 - t0).count();
  const bool over_budget =
      static_cast<double>(record_.t.solved_ns - record_.t.rx_ns) / 1000.0 > options_.budget_us;
  if (over_budget) ++metrics_.counters.frames_over_budget;
  record_.status = frame_status(record_.chains, solver_.chains(), over_budget);
  if (record_.status == FrameStatus::Degraded) ++metrics_.counters.frames_degraded;
  metrics_.count_subject_chains(record_.chains);
  record_.seq = next_seq_++;
  record_.source_frame = frame.source_frame;
  record_.markers = frame.markers;
  record_.t.pub_ns = realtime_ns();
  record_.total_us = static_cast<double>(record_.t.pub_ns - record_.t.rx_ns) / 1000.0;
  for (FramePublisher* p : publishers_) p->publish(record_);
  ++metrics_.counters.frames_published;
  metrics_.record_latency(record_.solve_us, record_.total_us);
  if (options_.prewarm_us > 0.0) {
    // The source's markers are only valid during this call; warm() runs on a copy (made after
    // the frame was published, so not on its path).
    warm_markers_.assign(frame.markers.begin(), frame.markers.end());
    record_.markers = warm_markers_;
  }
}

}  // namespace legik::server
