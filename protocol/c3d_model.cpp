// C3dParameter / C3dGroup / C3dFile accessors and factories.
#include <algorithm>
#include <bit>
#include <cctype>
#include <cstring>
#include <utility>

#include "protocol/c3d_bytes.hpp"
#include "protocol/c3d_file.hpp"
#include "protocol/c3d_format.hpp"
#include "protocol/c3d_internal.hpp"

namespace legik {
namespace {

bool iequals(std::string_view a, std::string_view b) noexcept {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::toupper(static_cast<unsigned char>(a[i])) !=
        std::toupper(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

std::string trimmed(const std::byte* p, std::size_t n) {
  std::string s(reinterpret_cast<const char*>(p), n);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  return s;
}

std::size_t type_size(C3dType t) noexcept {
  return t == C3dType::Char ? 1 : static_cast<std::size_t>(t);
}

//! Names of the continuation parameters: LABELS, LABELS2, LABELS3, ...
std::string continuation_name(std::string_view base, std::size_t index) {
  std::string name(base);
  if (index > 0) name += std::to_string(index + 1);
  return name;
}

}  // namespace

std::size_t C3dParameter::element_count() const noexcept {
  std::size_t n = 1;
  for (auto d : dimensions) n *= d;
  return n;
}

std::string C3dParameter::string() const {
  if (type != C3dType::Char) return {};
  return trimmed(data.data(), data.size());
}

std::vector<std::string> C3dParameter::strings() const {
  std::vector<std::string> out;
  if (type != C3dType::Char) return out;
  if (dimensions.size() < 2) {
    out.push_back(string());
    return out;
  }
  const std::size_t width = dimensions[0];
  if (width == 0) return out;
  const std::size_t count = data.size() / width;
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i) out.push_back(trimmed(data.data() + i * width, width));
  return out;
}

std::optional<double> C3dParameter::number(std::size_t i) const {
  const std::size_t size = type_size(type);
  if (type == C3dType::Char || (i + 1) * size > data.size()) return std::nullopt;
  const std::byte* p = data.data() + i * size;
  switch (type) {
    case C3dType::Byte:
      return static_cast<double>(static_cast<std::uint8_t>(p[0]));
    case C3dType::Int16:
      return static_cast<double>(c3d::load_i16(p, C3dProcessor::Intel));
    case C3dType::Float:
      return static_cast<double>(c3d::load_float(p, C3dProcessor::Intel));
    case C3dType::Char:
      break;
  }
  return std::nullopt;
}

std::vector<double> C3dParameter::numbers() const {
  std::vector<double> out;
  if (type == C3dType::Char) return out;
  const std::size_t n = data.size() / type_size(type);
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) out.push_back(*number(i));
  return out;
}

C3dParameter C3dParameter::make_string(std::string name, std::string_view value,
                                       std::string description) {
  C3dParameter p;
  p.name = std::move(name);
  p.description = std::move(description);
  p.type = C3dType::Char;
  p.dimensions = {static_cast<std::uint8_t>(std::min<std::size_t>(value.size(), 255))};
  const auto* b = reinterpret_cast<const std::byte*>(value.data());
  p.data.assign(b, b + p.dimensions[0]);
  return p;
}

C3dParameter C3dParameter::make_strings(std::string name, std::span<const std::string> values,
                                        std::size_t width, std::string description) {
  if (width == 0) {
    for (const auto& v : values) width = std::max(width, v.size());
    width = std::max<std::size_t>(width, 1);
  }
  width = std::min<std::size_t>(width, 255);
  C3dParameter p;
  p.name = std::move(name);
  p.description = std::move(description);
  p.type = C3dType::Char;
  p.dimensions = {static_cast<std::uint8_t>(width),
                  static_cast<std::uint8_t>(std::min<std::size_t>(values.size(), 255))};
  p.data.assign(width * p.dimensions[1], std::byte{' '});
  for (std::size_t i = 0; i < p.dimensions[1]; ++i) {
    const std::size_t n = std::min(width, values[i].size());
    std::memcpy(p.data.data() + i * width, values[i].data(), n);
  }
  return p;
}

C3dParameter C3dParameter::make_int16(std::string name, std::span<const std::int16_t> values,
                                      bool scalar, std::string description) {
  C3dParameter p;
  p.name = std::move(name);
  p.description = std::move(description);
  p.type = C3dType::Int16;
  if (!(scalar && values.size() == 1)) {
    p.dimensions = {static_cast<std::uint8_t>(std::min<std::size_t>(values.size(), 255))};
  }
  p.data.resize(2 * p.element_count());
  for (std::size_t i = 0; i < p.element_count(); ++i) {
    c3d::store_u16(p.data.data() + 2 * i, static_cast<std::uint16_t>(values[i]));
  }
  return p;
}

C3dParameter C3dParameter::make_float(std::string name, std::span<const float> values,
                                      bool scalar, std::string description) {
  C3dParameter p;
  p.name = std::move(name);
  p.description = std::move(description);
  p.type = C3dType::Float;
  if (!(scalar && values.size() == 1)) {
    p.dimensions = {static_cast<std::uint8_t>(std::min<std::size_t>(values.size(), 255))};
  }
  p.data.resize(4 * p.element_count());
  for (std::size_t i = 0; i < p.element_count(); ++i) {
    c3d::store_float(p.data.data() + 4 * i, values[i]);
  }
  return p;
}

const C3dParameter* C3dGroup::find(std::string_view param) const noexcept {
  for (const auto& p : parameters) {
    if (iequals(p.name, param)) return &p;
  }
  return nullptr;
}

C3dParameter* C3dGroup::find(std::string_view param) noexcept {
  return const_cast<C3dParameter*>(std::as_const(*this).find(param));
}

void C3dGroup::set(C3dParameter p) {
  if (auto* existing = find(p.name)) {
    if (p.description.empty()) p.description = existing->description;
    *existing = std::move(p);
  } else {
    parameters.push_back(std::move(p));
  }
}

const C3dGroup* C3dFile::find_group(std::string_view name) const noexcept {
  for (const auto& g : groups) {
    if (iequals(g.name, name)) return &g;
  }
  return nullptr;
}

C3dGroup* C3dFile::find_group(std::string_view name) noexcept {
  return const_cast<C3dGroup*>(std::as_const(*this).find_group(name));
}

C3dGroup& C3dFile::group(std::string_view name) {
  if (auto* g = find_group(name)) return *g;
  int id = 1;
  for (const auto& g : groups) id = std::max(id, g.id + 1);
  C3dGroup g;
  g.id = id;
  g.name = std::string(name);
  groups.push_back(std::move(g));
  return groups.back();
}

const C3dParameter* C3dFile::find(std::string_view group_name,
                                  std::string_view param) const noexcept {
  const auto* g = find_group(group_name);
  return g == nullptr ? nullptr : g->find(param);
}

namespace c3d {

std::vector<std::string> continued_strings(const C3dFile& file, std::string_view base,
                                           std::size_t count) {
  std::vector<std::string> out;
  out.reserve(count);
  const auto* g = file.find_group("POINT");
  for (std::size_t k = 0; g != nullptr && out.size() < count; ++k) {
    const auto* p = g->find(continuation_name(base, k));
    if (p == nullptr || p->type != C3dType::Char) break;
    for (auto& s : p->strings()) {
      if (out.size() == count) break;
      out.push_back(std::move(s));
    }
  }
  out.resize(count);
  return out;
}

void set_continued_strings(C3dFile& file, std::string_view base,
                           std::span<const std::string> values) {
  auto& g = file.group("POINT");
  std::size_t chunks = 0;
  for (std::size_t first = 0; first < values.size() || chunks == 0; first += kLabelsPerParameter) {
    const std::size_t n = std::min(kLabelsPerParameter, values.size() - first);
    g.set(C3dParameter::make_strings(continuation_name(base, chunks), values.subspan(first, n)));
    ++chunks;
  }
  // Drop stale continuations (e.g. LABELS3 left from a longer list).
  for (std::size_t k = chunks;; ++k) {
    const std::string name = continuation_name(base, k);
    const auto it = std::find_if(g.parameters.begin(), g.parameters.end(),
                                 [&](const C3dParameter& p) { return iequals(p.name, name); });
    if (it == g.parameters.end()) break;
    g.parameters.erase(it);
  }
}

}  // namespace c3d

std::vector<std::string> C3dFile::point_labels() const {
  return c3d::continued_strings(*this, "LABELS", point_count);
}

std::vector<std::string> C3dFile::point_descriptions() const {
  return c3d::continued_strings(*this, "DESCRIPTIONS", point_count);
}

std::string C3dFile::point_units() const {
  const auto* p = find("POINT", "UNITS");
  if (p == nullptr) return {};
  auto s = p->string();
  while (!s.empty() && s.front() == ' ') s.erase(s.begin());
  return s;
}

std::size_t C3dFile::analog_channels() const noexcept {
  if (analog_samples_per_frame == 0) return 0;
  return analog_words_per_frame / analog_samples_per_frame;
}

std::string_view to_string(C3dProcessor p) noexcept {
  switch (p) {
    case C3dProcessor::Intel:
      return "intel";
    case C3dProcessor::Dec:
      return "dec";
    case C3dProcessor::Mips:
      return "mips";
  }
  return "intel";
}

std::string_view to_string(C3dStorage s) noexcept {
  return s == C3dStorage::Int ? "int" : "float";
}

}  // namespace legik
