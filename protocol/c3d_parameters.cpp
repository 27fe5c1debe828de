// The C3D parameter section walk: groups and parameters, by next-item offset, bounded by the
// declared section (see shared/docs/c3d-notes.md for the quirks this survives).
#include <cstdint>
#include <map>
#include <string>

#include "protocol/c3d_bytes.hpp"
#include "protocol/c3d_internal.hpp"

namespace legik::c3d {
namespace {

std::string text(std::span<const std::byte> bytes, std::size_t pos, std::size_t n) {
  return {reinterpret_cast<const char*>(bytes.data() + pos), n};
}

//! A name as it can appear in a message: non-printable bytes become '?'.
std::string printable(std::string s) {
  for (auto& c : s) {
    if (c < 0x20 || c > 0x7E) c = '?';
  }
  return s;
}

struct Walker {
  std::span<const std::byte> bytes;
  const ParameterSection& section;
  C3dFile& file;
  std::map<int, std::size_t> group_index{};  // group id → index into file.groups

  void warn(std::string w) { file.warnings.push_back(std::move(w)); }

  C3dGroup& group_for(int id) {
    auto it = group_index.find(id);
    if (it != group_index.end()) return file.groups[it->second];
    group_index.emplace(id, file.groups.size());
    C3dGroup g;
    g.id = id;
    file.groups.push_back(std::move(g));
    return file.groups.back();
  }

  //! Description (length byte + chars) at pos, clipped to item_end; "" if the byte is missing.
  std::string description(std::size_t pos, std::size_t item_end) {
    if (pos >= item_end) return {};
    const std::size_t n = std::to_integer<std::size_t>(bytes[pos]);
    return text(bytes, pos + 1, std::min(n, item_end - pos - 1));
  }

  void read_group(int id, std::string name, bool locked, std::size_t body, std::size_t item_end) {
    auto& g = group_for(id);
    if (!g.name.empty()) {
      warn("group id " + std::to_string(id) + " defined twice (" + g.name + ", " + name +
           "); merged into the first");
      return;
    }
    g.name = std::move(name);
    g.locked = locked;
    g.description = description(body, item_end);
  }

  void read_parameter(int id, std::string name, bool locked, std::size_t body,
                      std::size_t item_end) {
    if (body + 2 > item_end) {
      warn("parameter " + name + " at byte " + std::to_string(body) + " is truncated; skipped");
      return;
    }
    const auto type = static_cast<std::int8_t>(bytes[body]);
    if (type != -1 && type != 1 && type != 2 && type != 4) {
      warn("parameter " + name + " has type " + std::to_string(type) + " at byte " +
           std::to_string(body) + " (expected -1, 1, 2 or 4); skipped");
      return;
    }
    C3dParameter p;
    p.name = std::move(name);
    p.locked = locked;
    p.type = static_cast<C3dType>(type);
    const std::size_t ndims = std::to_integer<std::size_t>(bytes[body + 1]);
    std::size_t pos = body + 2;
    if (pos + ndims > item_end) {
      warn("parameter " + p.name + ": " + std::to_string(ndims) + " dimensions at byte " +
           std::to_string(pos) + " run past the item; skipped");
      return;
    }
    std::size_t size = type == -1 ? 1 : static_cast<std::size_t>(type);
    for (std::size_t i = 0; i < ndims; ++i) {
      p.dimensions.push_back(std::to_integer<std::uint8_t>(bytes[pos + i]));
      size *= p.dimensions.back();
      if (size > item_end) break;  // cannot fit anyway; avoids overflow
    }
    pos += ndims;
    if (size > item_end - pos) {
      warn("parameter " + p.name + ": " + std::to_string(size) + " data bytes at byte " +
           std::to_string(pos) + " run past the item (" + std::to_string(item_end - pos) +
           " bytes left); skipped");
      return;
    }
    p.data.assign(bytes.begin() + static_cast<std::ptrdiff_t>(pos),
                  bytes.begin() + static_cast<std::ptrdiff_t>(pos + size));
    to_intel(p);
    p.description = description(pos + size, item_end);
    auto& g = group_for(id);
    if (g.find(p.name) != nullptr) {
      warn("duplicate parameter " + p.name + " in group id " + std::to_string(id) +
           "; both kept, lookups use the first");
    }
    g.parameters.push_back(std::move(p));
  }

  void to_intel(C3dParameter& p) const {
    const auto proc = section.processor;
    if (proc == C3dProcessor::Intel) return;
    if (p.type == C3dType::Int16) {
      for (std::size_t i = 0; i + 2 <= p.data.size(); i += 2) {
        store_u16(p.data.data() + i, load_u16(p.data.data() + i, proc));
      }
    } else if (p.type == C3dType::Float) {
      for (std::size_t i = 0; i + 4 <= p.data.size(); i += 4) {
        store_float(p.data.data() + i, load_float(p.data.data() + i, proc));
      }
    }
  }

  //! One item at pos; returns the position of the next item, or 0 to stop.
  std::size_t item(std::size_t pos) {
    const std::size_t end = section.end;
    const auto name_len = static_cast<std::int8_t>(bytes[pos]);
    const auto id = static_cast<std::int8_t>(bytes[pos + 1]);
    if (name_len == 0 || id == 0) return 0;  // end of the parameter list
    const std::size_t n = name_len < 0 ? static_cast<std::size_t>(-name_len)
                                       : static_cast<std::size_t>(name_len);
    const std::size_t off_pos = pos + 2 + n;
    if (off_pos + 2 > end) {
      warn("parameter item at byte " + std::to_string(pos) +
           " runs past the end of the parameter section; stopped");
      return 0;
    }
    std::string name = text(bytes, pos + 2, n);
    const std::string shown = printable(name);
    const auto next = load_i16(bytes.data() + off_pos, section.processor);
    std::size_t next_pos = off_pos + static_cast<std::size_t>(next);
    bool stop = next == 0;
    if (next < 0) {
      warn("next-item offset " + std::to_string(next) + " of \"" + shown + "\" at byte " +
           std::to_string(off_pos) + " points backwards; stopped");
      stop = true;
    } else if (next > 0 && next_pos > end) {
      warn("next-item offset of " + shown + " points past declared parameter section (" +
           std::to_string(section.blocks) + " blocks); stopped");
      stop = true;
    }
    // An item whose next-offset overshoots the section is still read up to that offset (its
    // bytes are in the file; Dance.c3d's LABELS is such an item), then the walk stops.
    std::size_t item_end = next_pos;
    if (next <= 0) item_end = end;
    if (next > 0 && next_pos > end) item_end = std::min(next_pos, bytes.size());
    if (id < 0) {
      read_group(-id, std::move(name), name_len < 0, off_pos + 2, item_end);
    } else {
      read_parameter(id, std::move(name), name_len < 0, off_pos + 2, item_end);
    }
    return stop ? 0 : next_pos;
  }

  void name_orphans() {
    std::map<std::string, int> names;
    for (auto& g : file.groups) {
      if (!g.name.empty() && !names.emplace(g.name, g.id).second) {
        warn("group name " + printable(g.name) + " used by ids " + std::to_string(names[g.name]) +
             " and " + std::to_string(g.id) + "; both kept, lookups use the first");
      }
      if (g.name.empty()) {
        g.name = "GROUP" + std::to_string(g.id);
        warn("parameters refer to group id " + std::to_string(g.id) +
             " that is never defined; named it " + g.name);
      }
    }
  }
};

}  // namespace

void read_parameters(std::span<const std::byte> bytes, const ParameterSection& section,
                     C3dFile& file) {
  Walker w{bytes, section, file};
  // Each item starts strictly after the previous one and inside [start, end): bounded loop.
  std::size_t pos = section.start + 4;
  while (pos != 0 && pos + 2 <= section.end) pos = w.item(pos);
  w.name_orphans();
}

}  // namespace legik::c3d
