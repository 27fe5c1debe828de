#include "server/recorder.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <spdlog/spdlog.h>

#include "protocol/c3d_stream_writer.hpp"
#include "protocol/file_error.hpp"
#include "protocol/subjects.hpp"

namespace legik::server {
namespace {

C3dSample sample_of(const Vec3& v) {
  if (!v.allFinite()) return C3dSample{};  // invalid: (0,0,0), residual -1
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z()), 0.0F};
}


C3dStreamLayout layout_of(std::span<const std::string> markers, const std::vector<ChainInfo>& chains,
                          double rate_hz) {
  C3dStreamLayout l;
  l.labels.assign(markers.begin(), markers.end());
  l.descriptions.assign(markers.size(), "");
  const std::vector<std::string> joints = recorded_joint_labels(chains);
  l.labels.insert(l.labels.end(), joints.begin(), joints.end());
  for (const ChainInfo& c : chains) {
    const std::string who = c.subject.empty() ? c.name : c.subject + " " + c.name;
    for (const std::string& j : c.joints) l.descriptions.push_back(who + " " + j + " solved by legikd " + c.algorithm);
  }
  l.rate = rate_hz;
  return l;
}

}  // namespace

std::vector<std::string> recorded_joint_labels(const std::vector<ChainInfo>& chains) {
  std::vector<std::string> out;
  // As `legik solve`: the solved points carry the subject prefix when the stream has several
  // subjects; a recording of one (prefixed or not) names them as a one-subject file's.
  const bool several = std::any_of(chains.begin(), chains.end(),
                                   [&](const ChainInfo& c) { return c.subject != chains.front().subject; });
  for (const ChainInfo& c : chains) {
    const std::string prefix = several ? subject_prefix(c.subject) : std::string();
    for (const std::string& joint : c.joints) {
      const auto dot = joint.find('.');
      const std::string base = dot == std::string::npos
                                   ? joint
                                   : std::string(c.name == "left" ? "L_" : c.name == "right" ? "R_" : c.name + "_") +
                                         joint.substr(dot + 1);
      // A joint named after a stream label that carries the prefix already keeps it once.
      push_solved_label(out, base.starts_with(prefix) ? std::string() : prefix, base, "_" + c.algorithm);
    }
  }
  return out;
}

Recorder::Recorder(const std::string& path, std::span<const std::string> marker_labels,
                   const std::vector<ChainInfo>& chains, double rate_hz, RecorderOptions options)
    : path_(path), markers_(marker_labels.size()), rotation_(options.marker_rotation),
      rotate_(!options.marker_rotation.isIdentity()) {
  const C3dStreamLayout layout = layout_of(marker_labels, chains, rate_hz);
  writer_ = std::make_unique<C3dStreamWriter>(path, layout, false);
  points_ = layout.labels.size();
  for (const ChainInfo& c : chains) chain_joints_.push_back(c.joints.size());
  const std::size_t frame_bytes = points_ * sizeof(C3dSample);
  const double wanted = std::max(256.0, 2.0 * std::max(1.0, options.frames_per_second));
  capacity_frames_ = std::max<std::size_t>(
      16, std::min(static_cast<std::size_t>(wanted), options.max_buffer_bytes / frame_bytes));
  max_backlog_frames_ = std::max(2 * capacity_frames_, static_cast<std::size_t>(options.max_backlog_seconds *
                                                                              std::max(1.0, options.frames_per_second)));
  front_.reserve(capacity_frames_ * points_);
  back_.reserve(capacity_frames_ * points_);
  thread_ = std::thread([this] { run(); });
}

Recorder::~Recorder() { finish(); }

void Recorder::publish(const FrameRecord& frame) {
  if (finished_) return;
  ++frames_seen_;
  if (front_.size() + points_ > front_.capacity() && !hand_over()) {
    ++dropped_front_;
    return;
  }
  const std::size_t n = std::min(frame.markers.size(), markers_);
  for (std::size_t i = 0; i < n; ++i) {
    const Marker& m = frame.markers[i];
    if (!m.valid()) {
      front_.push_back(C3dSample{});
    } else {
      front_.push_back(sample_of(rotate_ ? Vec3(rotation_ * to_vec(m)) : to_vec(m)));
    }
  }
  for (std::size_t i = n; i < markers_; ++i) front_.push_back(C3dSample{});
  // Exactly the announced joints of each chain: a chain not solved (or not in the frame) and a
  // joint the solve did not produce are written invalid.
  for (std::size_t c = 0; c < chain_joints_.size(); ++c) {
    const ChainFrame* chain = c < frame.chains.size() ? &frame.chains[c] : nullptr;
    const bool solved = chain != nullptr && chain->status != SolveStatus::InvalidInput;
    for (std::size_t j = 0; j < chain_joints_[c]; ++j) {
      front_.push_back(solved && j < chain->joint_count ? sample_of(chain->pos[j]) : C3dSample{});
    }
  }
}

bool Recorder::ready_for_next() const noexcept {
  if (finished_ || front_.size() + points_ <= front_.capacity()) return true;
  const std::lock_guard lock(mutex_);
  return !busy_ && back_.empty();
}

bool Recorder::hand_over() {
  if (front_.empty()) return true;
  {
    const std::lock_guard lock(mutex_);
    if (busy_ || !back_.empty()) return false;
    back_.swap(front_);
  }
  front_.clear();
  wake_.notify_one();
  return true;
}

void Recorder::on_tick(Metrics& metrics) {
  if (!finished_) (void)hand_over();
  const RecorderStats s = stats();
  metrics.counters.record_frames = s.frames_written;
  metrics.counters.record_dropped = s.frames_dropped;
  metrics.counters.record_errors = s.write_errors;
  metrics.record_flush_us = s.flush_us;
}

RecorderStats Recorder::stats() const {
  const std::lock_guard lock(mutex_);
  RecorderStats s = stats_;
  s.frames_dropped += dropped_front_;
  return s;
}

void Recorder::finish() {
  if (finished_) return;
  finished_ = true;
  {
    std::unique_lock lock(mutex_);
    wake_.wait(lock, [this] { return !busy_ && back_.empty(); });
    back_.swap(front_);
    stop_ = true;
  }
  front_.clear();
  wake_.notify_one();
  thread_.join();
  const RecorderStats s = stats();
  spdlog::info("recording {}: {} frames, {} dropped, {} write errors, flush p99 {:.0f} us max {:.0f} us", path_,
               s.frames_written, s.frames_dropped, s.write_errors, s.flush_us.quantile(0.99), s.flush_us.max());
}

void Recorder::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return stop_ || !back_.empty(); });
    busy_ = true;
    lock.unlock();
    write(back_);
    lock.lock();
    back_.clear();
    busy_ = false;
    wake_.notify_all();
    if (stop_) break;
  }
  lock.unlock();
  try {
    writer_->close();
  } catch (const std::exception& e) {
    spdlog::error("recording: {}", e.what());
    const std::lock_guard again(mutex_);
    ++stats_.write_errors;
  }
  const std::lock_guard again(mutex_);
  stats_.frames_written = writer_->frames_flushed();
}

// Writer thread, without the lock (back_ is ours while busy_).
void Recorder::write(std::span<const C3dSample> samples) {
  const std::size_t frames = samples.size() / points_;
  if (frames == 0 && writer_->frames_pending() == 0) return;
  std::size_t kept = frames;
  if (writer_->frames_pending() + frames > max_backlog_frames_) {
    kept = max_backlog_frames_ > writer_->frames_pending() ? max_backlog_frames_ - writer_->frames_pending() : 0;
  }
  writer_->append_samples(samples.first(kept * points_));
  const auto t0 = std::chrono::steady_clock::now();
  bool failed = false;
  try {
    writer_->flush();
  } catch (const std::exception& e) {
    failed = true;
    spdlog::error("recording: {} ({} frames kept for the next flush)", e.what(), writer_->frames_pending());
  }
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  const std::lock_guard lock(mutex_);
  stats_.frames_dropped += frames - kept;
  stats_.write_errors += failed ? 1 : 0;
  stats_.frames_written = writer_->frames_flushed();
  if (!failed) stats_.flush_us.record(us);
}

}  // namespace legik::server
