// C3D reader: header, parameter section, point and analog data. Every offset and count is
// checked against the bytes present before it is used.
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>

#include "protocol/c3d_bytes.hpp"
#include "protocol/c3d_format.hpp"
#include "protocol/c3d_internal.hpp"
#include "protocol/file_error.hpp"

namespace legik {
namespace {

using c3d::kBlockSize;

std::string hex(unsigned v) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string s = "0x";
  s += kDigits[(v >> 4) & 0xFU];
  s += kDigits[v & 0xFU];
  return s;
}

//! Frame layout decided from the header (the parameters only produce warnings).
struct Layout {
  std::size_t data_offset = 0;
  std::size_t header_frames = 0;
  std::size_t word_size = 2;
  std::size_t frame_bytes = 0;
  float factor = 1.0F;  //!< multiplies integer X/Y/Z
  bool unsigned_analog = false;
};

class Reader {
 public:
  Reader(std::span<const std::byte> bytes, std::string_view name) : bytes_(bytes), name_(name) {
    file_.source = name_;
  }

  C3dFile read() {
    const auto section = parameter_section();
    file_.processor = section.processor;
    read_header();
    c3d::read_parameters(bytes_, section, file_);
    const Layout layout = decide_layout();
    check_counts();
    read_data(layout);
    c3d::read_events(bytes_.first(kBlockSize), file_);
    warn_duplicate_labels();
    return std::move(file_);
  }

 private:
  [[noreturn]] void fail(const std::string& what, std::uint64_t offset) const {
    throw FileError(name_, what, offset);
  }
  void warn(std::string w) { file_.warnings.push_back(std::move(w)); }
  std::uint16_t u16(std::size_t off) const { return c3d::load_u16(bytes_.data() + off, proc()); }
  float f32(std::size_t off) const { return c3d::load_float(bytes_.data() + off, proc()); }
  C3dProcessor proc() const { return file_.processor; }

  c3d::ParameterSection parameter_section() {
    if (bytes_.empty()) fail("empty file (0 bytes): not a C3D file", 0);
    if (bytes_.size() < kBlockSize) {
      fail("file is " + std::to_string(bytes_.size()) +
               " bytes, shorter than the 512-byte C3D header block",
           bytes_.size());
    }
    const auto magic = std::to_integer<unsigned>(bytes_[1]);
    if (magic != c3d::kMagic) {
      fail("not a C3D file: header byte 1 is " + hex(magic) + ", expected 0x50", 1);
    }
    const auto block = std::to_integer<std::size_t>(bytes_[0]);
    if (block < 2) fail("parameter section block number " + std::to_string(block) + " is invalid", 0);
    c3d::ParameterSection s;
    s.start = (block - 1) * kBlockSize;
    if (s.start + 4 > bytes_.size()) {
      fail("parameter section at block " + std::to_string(block) + " (byte " +
               std::to_string(s.start) + ") starts past the end of the file (" +
               std::to_string(bytes_.size()) + " bytes)",
           0);
    }
    const auto code = std::to_integer<unsigned>(bytes_[s.start + 3]);
    if (code == c3d::kProcessorIntel) {
      s.processor = C3dProcessor::Intel;
    } else if (code == c3d::kProcessorDec) {
      s.processor = C3dProcessor::Dec;
    } else if (code == c3d::kProcessorMips) {
      s.processor = C3dProcessor::Mips;
    } else {
      fail("unknown processor type " + std::to_string(code) + " (expected 84, 85 or 86)",
           s.start + 3);
    }
    s.blocks = std::to_integer<std::size_t>(bytes_[s.start + 2]);
    s.end = s.start + s.blocks * kBlockSize;
    if (s.blocks == 0) warn("parameter section declares 0 blocks: no parameters read");
    if (s.end > bytes_.size()) {
      warn("parameter section declares " + std::to_string(s.blocks) +
           " blocks but the file ends at byte " + std::to_string(bytes_.size()));
      s.end = bytes_.size();
    }
    s.end = std::max(s.end, s.start + 4);
    return s;
  }

  void read_header() {
    file_.point_count = u16(c3d::kHeaderPointCount);
    file_.analog_words_per_frame = u16(c3d::kHeaderAnalogWords);
    file_.first_frame = u16(c3d::kHeaderFirstFrame);
    file_.max_interpolation_gap = u16(c3d::kHeaderMaxGap);
    file_.scale = f32(c3d::kHeaderScale);
    file_.analog_samples_per_frame = u16(c3d::kHeaderAnalogSamples);
    file_.rate = f32(c3d::kHeaderRate);
    if (!std::isfinite(file_.scale)) fail("header scale factor is not a finite number", c3d::kHeaderScale);
    if (!std::isfinite(file_.rate) || file_.rate < 0.0) {
      warn("header frame rate is not a positive number; using POINT:RATE if present");
      file_.rate = 0.0;
    }
    file_.storage = file_.scale < 0.0F ? C3dStorage::Float : C3dStorage::Int;
  }

  std::optional<double> param_number(std::string_view g, std::string_view p) const {
    const auto* par = file_.find(g, p);
    return par == nullptr ? std::nullopt : par->number();
  }

  std::size_t data_offset() {
    const std::size_t header_block = u16(c3d::kHeaderDataStart);
    const auto param_block = param_number("POINT", "DATA_START");
    std::size_t block = header_block;
    if (param_block && *param_block != static_cast<double>(header_block)) {
      warn("POINT:DATA_START=" + std::to_string(static_cast<long>(*param_block)) +
           " != header data block " + std::to_string(header_block));
    }
    if (block == 0 && param_block && *param_block >= 1) {
      block = static_cast<std::size_t>(static_cast<std::uint16_t>(*param_block));
      warn("header data block is 0; using POINT:DATA_START");
    }
    if (block == 0) fail("data start block is 0", c3d::kHeaderDataStart);
    const std::size_t offset = (block - 1) * kBlockSize;
    if (offset > bytes_.size()) {
      fail("data section starts at block " + std::to_string(block) + " (byte " +
               std::to_string(offset) + "), past the end of the file (" +
               std::to_string(bytes_.size()) + " bytes)",
           c3d::kHeaderDataStart);
    }
    return offset;
  }

  //! Header frame count; trials longer than 65535 frames keep the count in TRIAL or POINT:FRAMES.
  std::size_t header_frames() {
    const std::size_t first = u16(c3d::kHeaderFirstFrame);
    const std::size_t last = u16(c3d::kHeaderLastFrame);
    std::size_t frames = last >= first ? last - first + 1 : 0;
    if (last < first) {
      warn("header last frame " + std::to_string(last) + " < first frame " + std::to_string(first));
    }
    const auto* start = file_.find("TRIAL", "ACTUAL_START_FIELD");
    const auto* end = file_.find("TRIAL", "ACTUAL_END_FIELD");
    if (last == c3d::kMaxHeaderFrame && start != nullptr && end != nullptr &&
        start->type == C3dType::Int16 && end->type == C3dType::Int16 &&
        start->element_count() >= 2 && end->element_count() >= 2) {
      auto field = [](const C3dParameter& p) {
        const auto lo = static_cast<std::uint16_t>(*p.number(0));
        const auto hi = static_cast<std::uint16_t>(*p.number(1));
        return static_cast<std::size_t>(lo) | (static_cast<std::size_t>(hi) << 16);
      };
      const std::size_t s = field(*start);
      const std::size_t e = field(*end);
      if (e >= s && e - s + 1 > frames) {
        file_.first_frame = static_cast<std::int64_t>(s);
        return e - s + 1;
      }
    }
    if (const auto* pf = file_.find("POINT", "FRAMES"); pf != nullptr && pf->number()) {
      double v = *pf->number();
      if (pf->type == C3dType::Int16) v = static_cast<std::uint16_t>(static_cast<std::int16_t>(v));
      if (last == c3d::kMaxHeaderFrame && v > static_cast<double>(frames) && v < 4.3e9) {
        return static_cast<std::size_t>(v);
      }
      if (v != static_cast<double>(frames)) {
        warn("POINT:FRAMES=" + std::to_string(static_cast<long long>(v)) +
             " != header frame count " + std::to_string(frames) + "; using the header");
      }
    }
    return frames;
  }

  Layout decide_layout() {
    Layout l;
    l.data_offset = data_offset();
    l.header_frames = header_frames();
    l.word_size = file_.storage == C3dStorage::Float ? 4 : 2;
    l.frame_bytes = (file_.point_count * 4 + file_.analog_words_per_frame) * l.word_size;
    l.factor = std::fabs(file_.scale);
    if (file_.storage == C3dStorage::Int && l.factor == 0.0F) {
      const auto ps = param_number("POINT", "SCALE");
      l.factor = ps && std::isfinite(*ps) && *ps != 0.0 ? static_cast<float>(std::fabs(*ps)) : 1.0F;
      warn("header scale factor is 0; using " + std::to_string(l.factor));
    }
    if (const auto* fmt = file_.find("ANALOG", "FORMAT")) l.unsigned_analog = fmt->string() == "UNSIGNED";
    if (file_.rate == 0.0) {
      if (const auto r = param_number("POINT", "RATE"); r && std::isfinite(*r) && *r > 0) file_.rate = *r;
    }
    return l;
  }

  void check_counts() {
    if (const auto used = param_number("POINT", "USED")) {
      const auto n = static_cast<std::uint16_t>(static_cast<std::int64_t>(*used));
      if (n != file_.point_count) {
        warn("POINT:USED=" + std::to_string(n) + " != header points " +
             std::to_string(file_.point_count) + "; the header layout is used (" +
             std::to_string(file_.point_count) + " points)");
      }
    }
    if (const auto used = param_number("ANALOG", "USED")) {
      const auto n = static_cast<std::size_t>(static_cast<std::uint16_t>(static_cast<std::int64_t>(*used)));
      if (file_.analog_samples_per_frame != 0 && n != file_.analog_channels()) {
        warn("ANALOG:USED=" + std::to_string(n) + " != header analog channels " +
             std::to_string(file_.analog_channels()));
      }
    }
  }

  void read_data(const Layout& l) {
    std::size_t frames = l.header_frames;
    if (l.frame_bytes > 0) {
      const std::size_t fit = (bytes_.size() - l.data_offset) / l.frame_bytes;
      if (fit < frames) {
        warn("data section short: header says " + std::to_string(frames) + " frames of " +
             std::to_string(l.frame_bytes) + " bytes, the file holds " + std::to_string(fit) +
             " whole frames; read " + std::to_string(fit));
        frames = fit;
      }
    } else {
      frames = l.header_frames;
    }
    file_.frame_count = frames;
    if (l.frame_bytes == 0) return;
    file_.points.resize(frames * file_.point_count);
    file_.analog.resize(frames * file_.analog_words_per_frame);
    const std::byte* p = bytes_.data() + l.data_offset;
    for (std::size_t k = 0; k < frames; ++k, p += l.frame_bytes) decode_frame(p, k, l);
  }

  void decode_frame(const std::byte* p, std::size_t k, const Layout& l) {
    C3dSample* out = file_.points.data() + k * file_.point_count;
    float* analog = file_.analog.data() + k * file_.analog_words_per_frame;
    const std::size_t np = file_.point_count;
    const std::size_t na = file_.analog_words_per_frame;
    if (file_.storage == C3dStorage::Float) {
      if constexpr (std::endian::native == std::endian::little) {
        if (proc() == C3dProcessor::Intel) {
          static_assert(sizeof(C3dSample) == 16);
          std::memcpy(out, p, np * 16);
          std::memcpy(analog, p + np * 16, na * 4);
          return;
        }
      }
      for (std::size_t i = 0; i < np; ++i, p += 16) {
        out[i] = {f32at(p), f32at(p + 4), f32at(p + 8), f32at(p + 12)};
      }
      for (std::size_t i = 0; i < na; ++i, p += 4) analog[i] = f32at(p);
      return;
    }
    for (std::size_t i = 0; i < np; ++i, p += 8) {
      out[i] = {static_cast<float>(i16at(p)) * l.factor, static_cast<float>(i16at(p + 2)) * l.factor,
                static_cast<float>(i16at(p + 4)) * l.factor, static_cast<float>(i16at(p + 6))};
    }
    for (std::size_t i = 0; i < na; ++i, p += 2) {
      const std::uint16_t w = c3d::load_u16(p, proc());
      analog[i] = l.unsigned_analog ? static_cast<float>(w)
                                    : static_cast<float>(static_cast<std::int16_t>(w));
    }
  }
  float f32at(const std::byte* p) const { return c3d::load_float(p, proc()); }
  std::int16_t i16at(const std::byte* p) const { return c3d::load_i16(p, proc()); }

  void warn_duplicate_labels() {
    const auto labels = file_.point_labels();
    std::set<std::string> seen;
    std::string list;
    for (std::size_t i = 0; i < labels.size(); ++i) {
      if (labels[i].empty() || seen.insert(labels[i]).second) continue;
      list += (list.empty() ? "" : ", ") + labels[i] + " (point " + std::to_string(i) + ")";
    }
    if (!list.empty()) warn("duplicate point labels kept, lookups use the first: " + list);
  }

  std::span<const std::byte> bytes_;
  std::string name_;
  C3dFile file_;
};

}  // namespace

C3dFile parse_c3d(std::span<const std::byte> bytes, std::string_view name) {
  return Reader(bytes, name).read();
}

C3dFile read_c3d(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw FileError(name, "is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(name, "cannot open file");
  in.seekg(0, std::ios::end);
  const auto size = in.tellg();
  if (size < 0) throw FileError(name, "cannot determine file size");
  in.seekg(0, std::ios::beg);
  std::vector<std::byte> bytes(static_cast<std::size_t>(size));
  if (!in.read(reinterpret_cast<char*>(bytes.data()), size)) {
    throw FileError(name, "read failed", static_cast<std::uint64_t>(in.gcount()));
  }
  return parse_c3d(bytes, name);
}

}  // namespace legik
