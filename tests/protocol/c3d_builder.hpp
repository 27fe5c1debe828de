#pragma once

// Builds small C3D files byte by byte in any processor format, including the malformed
// layouts real writers produce, so each quirk in shared/docs/c3d-notes.md has a synthetic test.

#include <bit>
#include <cstdint>
#include <string>
#include <vector>

#include "protocol/c3d_file.hpp"

namespace legik::test {

class C3dBuilder {
 public:
  explicit C3dBuilder(C3dProcessor proc) : proc_(proc) {}

  void u16(std::vector<std::byte>& out, std::uint16_t v) const {
    const auto hi = static_cast<std::byte>(v >> 8);
    const auto lo = static_cast<std::byte>(v & 0xFFU);
    if (proc_ == C3dProcessor::Mips) {
      out.push_back(hi);
      out.push_back(lo);
    } else {
      out.push_back(lo);
      out.push_back(hi);
    }
  }

  void f32(std::vector<std::byte>& out, float v) const {
    std::uint32_t bits = std::bit_cast<std::uint32_t>(v);
    if (proc_ == C3dProcessor::Dec && v != 0.0F) {
      bits += 2U << 23;                 // VAX exponent bias is 2 higher
      bits = (bits >> 16) | (bits << 16);  // word-swapped
    }
    if (proc_ == C3dProcessor::Mips) {
      for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<std::byte>((bits >> s) & 0xFFU));
    } else {
      for (int s = 0; s <= 24; s += 8) out.push_back(static_cast<std::byte>((bits >> s) & 0xFFU));
    }
  }

  void group(int id, const std::string& name) {
    item_start(name, static_cast<std::int8_t>(-id));
    const std::size_t at = params_.size();
    u16(params_, 0);
    params_.push_back(std::byte{0});  // empty description
    patch_next(at, params_.size() - at);
  }

  //! One parameter; `with_description` false drops the description-length byte (old OptiTrack),
  //! `next_delta` overrides the next-item offset (0 = computed).
  void param(int id, const std::string& name, C3dType type, std::vector<std::uint8_t> dims,
             const std::vector<std::byte>& data, bool with_description = true,
             std::int32_t next_delta = 0) {
    item_start(name, static_cast<std::int8_t>(id));
    const std::size_t at = params_.size();
    u16(params_, 0);
    params_.push_back(static_cast<std::byte>(static_cast<std::int8_t>(type)));
    params_.push_back(static_cast<std::byte>(dims.size()));
    for (auto d : dims) params_.push_back(static_cast<std::byte>(d));
    params_.insert(params_.end(), data.begin(), data.end());
    if (with_description) params_.push_back(std::byte{0});
    patch_next(at, next_delta != 0 ? static_cast<std::size_t>(next_delta) : params_.size() - at);
  }

  void int_param(int id, const std::string& name, std::int16_t v) {
    std::vector<std::byte> d;
    u16(d, static_cast<std::uint16_t>(v));
    param(id, name, C3dType::Int16, {}, d);
  }

  void labels_param(int id, const std::string& name, const std::vector<std::string>& labels,
                    std::size_t width = 4) {
    std::vector<std::byte> d;
    for (const auto& l : labels) {
      for (std::size_t i = 0; i < width; ++i) {
        d.push_back(static_cast<std::byte>(i < l.size() ? l[i] : ' '));
      }
    }
    param(id, name, C3dType::Char,
          {static_cast<std::uint8_t>(width), static_cast<std::uint8_t>(labels.size())}, d);
  }

  //! Header fields; frames hold point_count * 4 values per frame (x, y, z, residual).
  struct Header {
    std::uint16_t points = 0;
    std::uint16_t first_frame = 1;
    std::uint16_t last_frame = 1;
    float scale = -1.0F;
    float rate = 100.0F;
    std::uint16_t data_block = 0;  //!< 0 = right after the parameter section
    int param_blocks = 0;          //!< 0 = as many as needed
  };

  std::vector<std::byte> build(const Header& h, const std::vector<float>& values) const {
    std::vector<std::byte> params = params_;
    params.push_back(std::byte{0});
    params.push_back(std::byte{0});
    const std::size_t blocks = (params.size() + 4 + 511) / 512;
    std::vector<std::byte> out(512, std::byte{0});
    out[0] = std::byte{2};
    out[1] = std::byte{0x50};
    std::vector<std::byte> words;
    u16(words, h.points);
    u16(words, 0);  // analog words
    u16(words, h.first_frame);
    u16(words, h.last_frame);
    u16(words, 0);
    f32(words, h.scale);
    u16(words, h.data_block != 0 ? h.data_block : static_cast<std::uint16_t>(2 + blocks));
    u16(words, 0);
    f32(words, h.rate);
    std::copy(words.begin(), words.end(), out.begin() + 2);
    const std::uint8_t proc_code = proc_ == C3dProcessor::Intel ? 84 : proc_ == C3dProcessor::Dec ? 85 : 86;
    const auto declared = static_cast<std::uint8_t>(h.param_blocks != 0 ? h.param_blocks : static_cast<int>(blocks));
    out.insert(out.end(), {std::byte{1}, std::byte{0x50}, std::byte{declared}, std::byte{proc_code}});
    out.insert(out.end(), params.begin(), params.end());
    out.resize(512 * (1 + blocks), std::byte{0});
    for (std::size_t i = 0; i < values.size(); ++i) {
      if (h.scale < 0.0F) {
        f32(out, values[i]);
      } else {
        const float v = (i % 4 == 3) ? values[i] : values[i] / h.scale;
        u16(out, static_cast<std::uint16_t>(static_cast<std::int16_t>(v)));
      }
    }
    return out;
  }

 private:
  void item_start(const std::string& name, std::int8_t id) {
    params_.push_back(static_cast<std::byte>(name.size()));
    params_.push_back(static_cast<std::byte>(id));
    for (char c : name) params_.push_back(static_cast<std::byte>(c));
  }
  void patch_next(std::size_t at, std::size_t next) {
    std::vector<std::byte> w;
    u16(w, static_cast<std::uint16_t>(next));
    params_[at] = w[0];
    params_[at + 1] = w[1];
  }

  C3dProcessor proc_;
  std::vector<std::byte> params_;
};

}  // namespace legik::test
