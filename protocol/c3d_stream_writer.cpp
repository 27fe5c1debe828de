#include "protocol/c3d_stream_writer.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <fcntl.h>
#include <unistd.h>

#include "protocol/c3d_bytes.hpp"
#include "protocol/c3d_format.hpp"
#include "protocol/c3d_internal.hpp"
#include "protocol/file_error.hpp"

namespace legik {
namespace {

//! A frame count past the 16-bit header words: its parameters (float POINT:FRAMES,
//! TRIAL:ACTUAL_*_FIELD) are the largest the section will ever hold.
constexpr std::size_t kLongTrialFrames = std::size_t{c3d::kMaxHeaderFrame} + 2;

C3dFile empty_file(const std::string& name, const C3dStreamLayout& layout) {
  if (layout.labels.empty()) throw std::invalid_argument(name + ": a C3D recording needs at least one point");
  if (layout.labels.size() > 65535) throw std::invalid_argument(name + ": too many points for a C3D file");
  if (!(layout.rate > 0.0)) throw std::invalid_argument(name + ": the frame rate must be > 0");
  Trial trial;
  trial.source = name;
  trial.rate = layout.rate;
  trial.units = "m";
  C3dFile f = c3d_from_trial(trial);
  add_points(f, layout.labels, layout.descriptions, {});
  return f;
}

std::string errno_text(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

}  // namespace

C3dStreamWriter::C3dStreamWriter(const std::filesystem::path& path, const C3dStreamLayout& layout,
                                 bool replace_existing)
    : name_(path.string()), head_(empty_file(path.string(), layout)) {
  point_count_ = head_.point_count;
  frame_bytes_ = point_count_ * 16;
  // Reserve the parameter blocks a long trial needs, plus one, so flushes rewrite them in place.
  head_.frame_count = kLongTrialFrames;
  parameter_blocks_ = (c3d::encode_head(head_).size() - c3d::kBlockSize) / c3d::kBlockSize + 1;
  head_.frame_count = 0;
  const std::vector<std::byte> head = head_for(0);
  data_offset_ = head.size();
  const int mode = replace_existing ? O_TRUNC : O_EXCL;
  fd_ = ::open(name_.c_str(), O_WRONLY | O_CREAT | mode | O_CLOEXEC, 0644);
  if (fd_ < 0 && errno == EEXIST) {
    throw FileError(name_, "already exists (a recording is never overwritten: remove it or choose another name)");
  }
  if (fd_ < 0) throw FileError(name_, errno_text("cannot create the recording"));
  try {
    write_at(head.data(), head.size(), 0);
    sync();
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
  pending_.reserve(frame_bytes_ * 256);
}

C3dStreamWriter::~C3dStreamWriter() {
  try {
    close();
  } catch (const std::exception&) {  // NOLINT(bugprone-empty-catch): see the header
  }
}

std::size_t C3dStreamWriter::frames_pending() const noexcept {
  return frame_bytes_ == 0 ? 0 : pending_.size() / frame_bytes_;
}

void C3dStreamWriter::append(std::span<const Marker> metres) {
  if (fd_ < 0) throw std::logic_error(name_ + ": append after close");
  if (metres.size() != point_count_) {
    throw std::invalid_argument(name_ + ": frame has " + std::to_string(metres.size()) +
                                " markers, the recording " + std::to_string(point_count_) + " points");
  }
  const std::size_t at = pending_.size();
  pending_.resize(at + frame_bytes_);
  std::byte* p = pending_.data() + at;
  for (const Marker& m : metres) {
    C3dSample s;  // missing: (0,0,0), residual -1
    if (m.valid()) s = {static_cast<float>(m.x), static_cast<float>(m.y), static_cast<float>(m.z), 0.0F};
    c3d::store_sample(p, s);
    p += 16;
  }
}

void C3dStreamWriter::append_samples(std::span<const C3dSample> samples) {
  if (fd_ < 0) throw std::logic_error(name_ + ": append after close");
  if (samples.size() % point_count_ != 0) {
    throw std::invalid_argument(name_ + ": " + std::to_string(samples.size()) +
                                " samples are not whole frames of " + std::to_string(point_count_) + " points");
  }
  const std::size_t at = pending_.size();
  pending_.resize(at + samples.size() * 16);
  std::byte* p = pending_.data() + at;
  for (const C3dSample& s : samples) {
    c3d::store_sample(p, s);
    p += 16;
  }
}

void C3dStreamWriter::flush() {
  if (fd_ < 0) return;
  const std::size_t frames = frames_pending();
  if (frames == 0) return;
  // Data first and synced, then the header that declares it: a header never claims frames that
  // are not on disk.
  write_at(pending_.data(), pending_.size(), data_offset_ + flushed_ * frame_bytes_);
  sync();
  const std::vector<std::byte> head = head_for(flushed_ + frames);
  write_at(head.data(), head.size(), 0);
  sync();
  flushed_ += frames;
  pending_.clear();
}

void C3dStreamWriter::close() {
  if (fd_ < 0) return;
  try {
    flush();
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
  const int rc = ::close(fd_);
  fd_ = -1;
  if (rc != 0) throw FileError(name_, errno_text("closing the recording failed"));
}

std::vector<std::byte> C3dStreamWriter::head_for(std::size_t frames) {
  head_.frame_count = frames;
  std::vector<std::byte> head = c3d::encode_head(head_, parameter_blocks_);
  if (head.size() != c3d::kBlockSize * (1 + parameter_blocks_)) {
    throw FileError(name_, "the parameter section outgrew the " + std::to_string(parameter_blocks_) +
                               " blocks reserved for it");
  }
  return head;
}

void C3dStreamWriter::write_at(const std::byte* data, std::size_t size, std::size_t offset) {
  std::size_t done = 0;
  while (done < size) {
    const ::ssize_t n = ::pwrite(fd_, data + done, size - done, static_cast<::off_t>(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      if (n == 0) errno = EIO;
      throw FileError(name_, errno_text("write failed"), offset + done);
    }
    done += static_cast<std::size_t>(n);
  }
}

void C3dStreamWriter::sync() {
  if (::fdatasync(fd_) != 0) throw FileError(name_, errno_text("fdatasync failed"));
}

}  // namespace legik
