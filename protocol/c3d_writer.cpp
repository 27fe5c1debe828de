// C3D writer: Intel processor, float storage. Every group and parameter is written back; the
// parameters that describe the layout (POINT:USED/DATA_START/FRAMES/SCALE/RATE, ANALOG:USED,
// TRIAL:ACTUAL_*_FIELD for long trials) are rewritten so the file is consistent.
#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>

#include <fcntl.h>
#include <unistd.h>

#include "protocol/c3d_bytes.hpp"
#include "protocol/c3d_format.hpp"
#include "protocol/c3d_internal.hpp"
#include "protocol/file_error.hpp"

namespace legik {
namespace {

using c3d::kBlockSize;

void put_u16(std::vector<std::byte>& out, std::uint16_t v) {
  out.push_back(static_cast<std::byte>(v & 0xFFU));
  out.push_back(static_cast<std::byte>(v >> 8));
}

void put_text(std::vector<std::byte>& out, std::string_view s) {
  for (char c : s) out.push_back(static_cast<std::byte>(c));
}

std::string_view clipped(std::string_view s, std::size_t max) { return s.substr(0, std::min(s.size(), max)); }

//! One group or parameter record. `next` is patched once the following item's position is known.
void put_item(std::vector<std::byte>& out, const std::string& source, int id, bool locked,
              std::string_view name, const C3dParameter* p, std::string_view description) {
  name = clipped(name, c3d::kMaxNameLength);
  description = clipped(description, c3d::kMaxDescriptionLength);
  const auto len = static_cast<std::int8_t>(name.size());
  out.push_back(static_cast<std::byte>(locked ? -len : len));
  out.push_back(static_cast<std::byte>(static_cast<std::int8_t>(id)));
  put_text(out, name);
  const std::size_t next_at = out.size();
  put_u16(out, 0);
  if (p != nullptr) {
    out.push_back(static_cast<std::byte>(static_cast<std::int8_t>(p->type)));
    out.push_back(static_cast<std::byte>(p->dimensions.size()));
    for (auto d : p->dimensions) out.push_back(static_cast<std::byte>(d));
    const std::size_t size = (p->type == C3dType::Char ? 1 : static_cast<std::size_t>(p->type)) *
                             p->element_count();
    if (p->data.size() != size) {
      throw FileError(source, "parameter " + std::string(name) + " holds " +
                                  std::to_string(p->data.size()) + " data bytes, its dimensions need " +
                                  std::to_string(size));
    }
    out.insert(out.end(), p->data.begin(), p->data.end());
  }
  out.push_back(static_cast<std::byte>(description.size()));
  put_text(out, description);
  const std::size_t next = out.size() - next_at;
  if (next > 32767) {
    throw FileError(source, "parameter " + std::string(name) + " is too large for a C3D item (" +
                                std::to_string(next) + " bytes)");
  }
  c3d::store_u16(out.data() + next_at, static_cast<std::uint16_t>(next));
}

std::vector<std::byte> encode_parameters(const C3dFile& f, std::size_t min_blocks) {
  std::vector<std::byte> out = {std::byte{1}, std::byte{c3d::kMagic}, std::byte{0},
                                std::byte{c3d::kProcessorIntel}};
  for (const auto& g : f.groups) {
    if (g.id <= 0 || g.id > 127) {
      throw FileError(f.source, "group " + g.name + " has id " + std::to_string(g.id) +
                                    " (must be 1..127)");
    }
    put_item(out, f.source, -g.id, g.locked, g.name, nullptr, g.description);
    for (const auto& p : g.parameters) put_item(out, f.source, g.id, p.locked, p.name, &p, p.description);
  }
  // The terminating item: name length 0. Pad to whole blocks.
  out.push_back(std::byte{0});
  out.push_back(std::byte{0});
  const std::size_t blocks = std::max((out.size() + kBlockSize - 1) / kBlockSize, min_blocks);
  if (blocks > 255) throw FileError(f.source, "parameter section exceeds 255 blocks");
  out.resize(blocks * kBlockSize, std::byte{0});
  out[2] = static_cast<std::byte>(blocks);
  return out;
}

//! The file's groups with the layout parameters set to match its header and data (no data copied).
C3dFile consistent_copy(const C3dFile& in, std::size_t data_block) {
  C3dFile f;
  f.source = in.source;
  f.scale = in.scale;
  f.rate = in.rate;
  f.first_frame = in.first_frame;
  f.point_count = in.point_count;
  f.frame_count = in.frame_count;
  f.analog_words_per_frame = in.analog_words_per_frame;
  f.analog_samples_per_frame = in.analog_samples_per_frame;
  f.groups = in.groups;
  auto& point = f.group("POINT");
  point.set(C3dParameter::make_int16("USED", std::array{static_cast<std::int16_t>(f.point_count)}));
  point.set(C3dParameter::make_int16("DATA_START", std::array{static_cast<std::int16_t>(data_block)}));
  if (f.frame_count <= c3d::kMaxHeaderFrame) {
    point.set(C3dParameter::make_int16("FRAMES", std::array{static_cast<std::int16_t>(f.frame_count)}));
  } else {
    point.set(C3dParameter::make_float("FRAMES", std::array{static_cast<float>(f.frame_count)}));
  }
  const float scale = f.scale == 0.0F ? -1.0F : -std::fabs(f.scale);
  point.set(C3dParameter::make_float("SCALE", std::array{scale}));
  point.set(C3dParameter::make_float("RATE", std::array{static_cast<float>(f.rate)}));
  if (f.analog_words_per_frame > 0 || f.find_group("ANALOG") != nullptr) {
    f.group("ANALOG").set(C3dParameter::make_int16(
        "USED", std::array{static_cast<std::int16_t>(f.analog_channels())}));
  }
  const std::int64_t last = f.first_frame + static_cast<std::int64_t>(f.frame_count) - 1;
  if (last > static_cast<std::int64_t>(c3d::kMaxHeaderFrame) || f.first_frame < 0) {
    auto field = [](std::int64_t v) {
      const auto u = static_cast<std::uint32_t>(std::max<std::int64_t>(v, 0));
      return std::array{static_cast<std::int16_t>(u & 0xFFFFU), static_cast<std::int16_t>(u >> 16)};
    };
    auto& trial = f.group("TRIAL");
    trial.set(C3dParameter::make_int16("ACTUAL_START_FIELD", field(f.first_frame), false));
    trial.set(C3dParameter::make_int16("ACTUAL_END_FIELD", field(last), false));
  }
  return f;
}

void put_header(std::byte* h, const C3dFile& f, std::size_t data_block) {
  h[0] = std::byte{2};
  h[1] = std::byte{c3d::kMagic};
  auto clamp16 = [](std::int64_t v) {
    return static_cast<std::uint16_t>(std::clamp<std::int64_t>(v, 0, c3d::kMaxHeaderFrame));
  };
  const std::int64_t last = f.first_frame + static_cast<std::int64_t>(f.frame_count) - 1;
  c3d::store_u16(h + c3d::kHeaderPointCount, static_cast<std::uint16_t>(f.point_count));
  c3d::store_u16(h + c3d::kHeaderAnalogWords, static_cast<std::uint16_t>(f.analog_words_per_frame));
  c3d::store_u16(h + c3d::kHeaderFirstFrame, clamp16(f.first_frame));
  c3d::store_u16(h + c3d::kHeaderLastFrame, clamp16(last));
  c3d::store_u16(h + c3d::kHeaderMaxGap, f.max_interpolation_gap);
  c3d::store_float(h + c3d::kHeaderScale, f.scale == 0.0F ? -1.0F : -std::fabs(f.scale));
  c3d::store_u16(h + c3d::kHeaderDataStart, static_cast<std::uint16_t>(data_block));
  c3d::store_u16(h + c3d::kHeaderAnalogSamples, static_cast<std::uint16_t>(f.analog_samples_per_frame));
  c3d::store_float(h + c3d::kHeaderRate, static_cast<float>(f.rate));
  std::size_t n = 0;
  for (const auto& e : f.events) {
    if (!e.from_header || n == c3d::kMaxHeaderEvents) continue;
    c3d::store_float(h + c3d::kHeaderEventTimes + 4 * n, static_cast<float>(e.time));
    h[c3d::kHeaderEventFlags + n] = e.displayed ? std::byte{0} : std::byte{1};
    for (std::size_t i = 0; i < c3d::kEventLabelSize; ++i) {
      h[c3d::kHeaderEventLabels + c3d::kEventLabelSize * n + i] =
          static_cast<std::byte>(i < e.label.size() ? e.label[i] : ' ');
    }
    ++n;
  }
  if (n > 0) {
    c3d::store_u16(h + c3d::kHeaderEventKey, c3d::kEventKey);
    c3d::store_u16(h + c3d::kHeaderEventCount, static_cast<std::uint16_t>(n));
  }
}

void check_encodable(const C3dFile& f) {
  if (f.point_count > 65535 || f.analog_words_per_frame > 65535) {
    throw FileError(f.source, "too many points or analog words per frame for a C3D header");
  }
  if (f.points.size() != f.frame_count * f.point_count ||
      f.analog.size() != f.frame_count * f.analog_words_per_frame) {
    throw FileError(f.source, "point/analog arrays do not match frame_count x per-frame counts");
  }
}

}  // namespace

namespace c3d {

std::vector<std::byte> encode_head(const C3dFile& file, std::size_t min_parameter_blocks) {
  // The parameter size does not depend on the DATA_START value, so two passes settle it.
  const std::size_t guess =
      2 + encode_parameters(consistent_copy(file, 0), min_parameter_blocks).size() / kBlockSize;
  const std::vector<std::byte> params =
      encode_parameters(consistent_copy(file, guess), min_parameter_blocks);
  const std::size_t data_block = 2 + params.size() / kBlockSize;
  std::vector<std::byte> out(kBlockSize + params.size(), std::byte{0});
  put_header(out.data(), file, data_block);
  std::memcpy(out.data() + kBlockSize, params.data(), params.size());
  return out;
}

}  // namespace c3d

std::vector<std::byte> encode_c3d(const C3dFile& file) {
  check_encodable(file);
  const C3dFile& f = file;
  std::vector<std::byte> out = c3d::encode_head(file);
  const std::size_t head = out.size();
  const std::size_t frame_bytes = (f.point_count * 4 + f.analog_words_per_frame) * 4;
  out.resize(head + f.frame_count * frame_bytes, std::byte{0});
  std::byte* p = out.data() + head;
  for (std::size_t k = 0; k < f.frame_count; ++k) {
    for (std::size_t i = 0; i < f.point_count; ++i, p += 16) c3d::store_sample(p, f.sample(k, i));
    for (std::size_t i = 0; i < f.analog_words_per_frame; ++i, p += 4) {
      c3d::store_float(p, f.analog[k * f.analog_words_per_frame + i]);
    }
  }
  return out;
}

void write_c3d(const C3dFile& file, const std::filesystem::path& path) {
  const std::vector<std::byte> bytes = encode_c3d(file);
  const std::string name = path.string();
  // A temporary name in the same directory (same file system), unique per process.
  const std::string tmp = name + ".tmp" + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw FileError(name, std::string("cannot create temporary file: ") + std::strerror(errno));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ::ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  const int write_errno = errno;
  const bool ok = done == bytes.size() && ::fsync(fd) == 0;
  ::close(fd);
  if (!ok) {
    ::unlink(tmp.c_str());
    throw FileError(name, std::string("write failed: ") + std::strerror(write_errno), done);
  }
  if (::rename(tmp.c_str(), name.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    throw FileError(name, std::string("cannot rename temporary file into place: ") + std::strerror(e));
  }
}

}  // namespace legik
