#pragma once

// legikd --record FILE.c3d: every published frame's input markers (under the stream's labels) and
// solved joints (as points "<label>_<algorithm>", a named subject's "A:<label>_<algorithm>", like
// `legik solve` writes them; invalid where the chain was not solved) go to a C3D file through
// C3dStreamWriter.
//
// The receive path only copies the frame into a preallocated buffer. Once a second (App's tick),
// or earlier when the buffer is full, the buffer is handed to a writer thread that writes it,
// fdatasync()s and rewrites the header: the io_context thread never waits for the disk. If the
// writer is still busy when the buffer is full, the frame is dropped and counted. Write errors are
// logged and counted; the frames stay queued in the writer and the next flush retries them (up to
// a bound, after which new frames are dropped and counted).

#include <condition_variable>
#include <cstddef>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "protocol/c3d_file.hpp"
#include "server/metrics.hpp"
#include "server/source_frame.hpp"
#include "server/stream_types.hpp"

namespace legik {
class C3dStreamWriter;
}

namespace legik::server {

struct RecorderOptions {
  double frames_per_second = 120.0;  //!< expected input rate (sizes the buffers: ~2 s of frames)
  std::size_t max_buffer_bytes = std::size_t{8} << 20;  //!< cap of each of the two buffers
  double max_backlog_seconds = 60.0;  //!< unwritten frames kept across write errors
  //! Applied to the input markers so they share the published joints' axes (outputs.up).
  Mat3 marker_rotation = Mat3::Identity();
};

//! What a recording's writer thread reports (read on the io_context thread at each tick).
struct RecorderStats {
  std::uint64_t frames_written = 0;  //!< frames in the file (completed flushes)
  std::uint64_t frames_dropped = 0;  //!< frames not recorded (buffer full, backlog bound)
  std::uint64_t write_errors = 0;    //!< failed flushes
  LatencyHistogram flush_us;         //!< duration of each flush (write + 2 x fdatasync)
};

class Recorder final : public FramePublisher {
 public:
  //! Creates `path` (a valid 0-frame C3D; an existing file is refused) and starts the writer
  //! thread. `marker_labels` are the stream's labels; `chains` the published chains. Throws
  //! FileError naming the file when it cannot be created.
  Recorder(const std::string& path, std::span<const std::string> marker_labels,
           const std::vector<ChainInfo>& chains, double rate_hz, RecorderOptions options = {});
  //! finish()
  ~Recorder() override;
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  //! Copies the frame into the buffer (no allocation, no I/O).
  void publish(const FrameRecord& frame) override;
  //! The buffer has room for a frame, or the writer is idle (the full buffer can be handed over).
  [[nodiscard]] bool ready_for_next() const noexcept override;
  //! Hands the buffered frames to the writer (flush) and copies its figures into `metrics`.
  void on_tick(Metrics& metrics);
  //! Writes everything buffered, finalises and closes the file, stops the thread. Idempotent;
  //! errors are logged (and counted in stats()).
  void finish();
  [[nodiscard]] RecorderStats stats() const;
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  [[nodiscard]] std::size_t point_count() const noexcept { return points_; }
  //! Frames handed to publish() so far (recorded or dropped): the next frame's index.
  [[nodiscard]] std::uint64_t frames_seen() const noexcept { return frames_seen_; }

 private:
  bool hand_over();  //!< io thread: front_ -> back_ if the writer is idle
  void run();        //!< writer thread
  void write(std::span<const C3dSample> samples);

  std::string path_;
  std::size_t markers_ = 0;
  Mat3 rotation_ = Mat3::Identity();
  bool rotate_ = false;
  std::size_t points_ = 0;
  std::vector<std::size_t> chain_joints_;  //!< recorded joints per chain (ChainInfo::joints)
  std::size_t capacity_frames_ = 0;
  std::size_t max_backlog_frames_ = 0;
  std::unique_ptr<C3dStreamWriter> writer_;
  std::vector<C3dSample> front_;  //!< io thread only
  std::uint64_t dropped_front_ = 0;
  std::uint64_t frames_seen_ = 0;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::vector<C3dSample> back_;  //!< handed to the writer; owned by it while busy_
  bool busy_ = false;
  bool stop_ = false;
  bool finished_ = false;
  RecorderStats stats_;  //!< guarded by mutex_ (dropped: writer-side drops only)
  std::thread thread_;
};

//! The recorded names of the solved joints, chain by chain: "<marker>_<algorithm>" for a joint
//! that is a marker, "<L|R>_<joint>_<algorithm>" for a joint centre ("left.hip" -> "L_hip_lsq"),
//! behind the chain's subject prefix when the chains are of several subjects ("A:LKNE_fabrik", "A:L_hip_lsq"), made
//! unique as `legik solve` does (push_solved_label: a second "LASI_fabrik" becomes "LASI2_fabrik").
[[nodiscard]] std::vector<std::string> recorded_joint_labels(const std::vector<ChainInfo>& chains);

}  // namespace legik::server
