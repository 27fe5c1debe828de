#pragma once

// An incremental C3D writer (Intel float) for recordings whose length is not known in advance.
//
// The file is valid from the moment it is opened: the header and the parameter section describe
// the frames flushed so far. append() buffers frames in memory; flush() writes them through to the
// OS, fdatasync()s, then rewrites the header and parameters in place (header last frame,
// POINT:FRAMES, TRIAL:ACTUAL_END_FIELD beyond 65535 frames) and fdatasync()s again. The parameter
// section is reserved at open with room for the long-trial parameters, so DATA_START never moves.
// If the process dies at any point, the file reads back up to the last completed flush with header
// and parameters consistent (frames written after it lie beyond the declared count and are ignored).

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "protocol/c3d_file.hpp"
#include "protocol/marker.hpp"

namespace legik {

//! What a streamed file holds per frame; fixed for the file's lifetime.
struct C3dStreamLayout {
  std::vector<std::string> labels;        //!< one point per label, in frame order
  std::vector<std::string> descriptions;  //!< empty, or one per label
  double rate = 0.0;                      //!< frames per second (> 0)
};

class C3dStreamWriter {
 public:
  //! Creates `path` (truncating an existing file when `replace_existing`, else refusing it) and
  //! writes a valid 0-frame file. Throws FileError naming the file (exists, cannot create, write
  //! failed) or std::invalid_argument (no labels, bad rate, descriptions).
  C3dStreamWriter(const std::filesystem::path& path, const C3dStreamLayout& layout,
                  bool replace_existing = true);
  //! Closes without throwing (a final flush error is lost: call close() to see it).
  ~C3dStreamWriter();
  C3dStreamWriter(const C3dStreamWriter&) = delete;
  C3dStreamWriter& operator=(const C3dStreamWriter&) = delete;

  //! Buffers one frame: `metres` holds one marker per label (missing markers written invalid).
  //! Throws std::invalid_argument on a size mismatch, std::logic_error after close().
  void append(std::span<const Marker> metres);
  //! Buffers frames already encoded as samples in metres (point_count() per frame).
  void append_samples(std::span<const C3dSample> samples);
  //! Writes the buffered frames and brings the header and parameters up to date (see above).
  //! On failure throws FileError; the buffered frames are kept and the next flush retries them,
  //! and the file still describes the last successful flush.
  void flush();
  //! flush() and close the file. Idempotent. Throws FileError like flush() (the file is closed
  //! regardless).
  void close();

  [[nodiscard]] std::size_t point_count() const noexcept { return point_count_; }
  //! Frames in the file as its header describes them (completed flushes).
  [[nodiscard]] std::size_t frames_flushed() const noexcept { return flushed_; }
  //! Frames buffered, not yet flushed.
  [[nodiscard]] std::size_t frames_pending() const noexcept;
  //! Byte offset of frame 0 (DATA_START - 1 blocks).
  [[nodiscard]] std::size_t data_offset() const noexcept { return data_offset_; }
  [[nodiscard]] const std::string& path() const noexcept { return name_; }

 private:
  void write_at(const std::byte* data, std::size_t size, std::size_t offset);
  void sync();
  [[nodiscard]] std::vector<std::byte> head_for(std::size_t frames);

  std::string name_;
  int fd_ = -1;
  C3dFile head_;  //!< groups and counts of the file (no point data)
  std::size_t point_count_ = 0;
  std::size_t frame_bytes_ = 0;
  std::size_t parameter_blocks_ = 0;
  std::size_t data_offset_ = 0;
  std::size_t flushed_ = 0;
  std::vector<std::byte> pending_;  //!< encoded frames not yet written
};

}  // namespace legik
