// C3D events: the header event block (up to 18 four-character labels) and the EVENT group.
#include <algorithm>

#include "protocol/c3d_bytes.hpp"
#include "protocol/c3d_format.hpp"
#include "protocol/c3d_internal.hpp"

namespace legik::c3d {
namespace {

void read_header_events(std::span<const std::byte> header, C3dFile& file) {
  const auto proc = file.processor;
  if (load_u16(header.data() + kHeaderEventKey, proc) != kEventKey) return;
  const std::size_t declared = load_u16(header.data() + kHeaderEventCount, proc);
  if (declared > kMaxHeaderEvents) {
    file.warnings.push_back("header declares " + std::to_string(declared) +
                            " events, at most 18 fit; read 18");
  }
  const std::size_t n = std::min(declared, kMaxHeaderEvents);
  for (std::size_t i = 0; i < n; ++i) {
    C3dEvent e;
    e.from_header = true;
    e.time = load_float(header.data() + kHeaderEventTimes + 4 * i, proc);
    e.displayed = header[kHeaderEventFlags + i] == std::byte{0};
    std::string label(reinterpret_cast<const char*>(header.data() + kHeaderEventLabels +
                                                    kEventLabelSize * i),
                      kEventLabelSize);
    while (!label.empty() && (label.back() == ' ' || label.back() == '\0')) label.pop_back();
    e.label = std::move(label);
    file.events.push_back(std::move(e));
  }
}

void read_group_events(C3dFile& file) {
  const auto* g = file.find_group("EVENT");
  if (g == nullptr) return;
  const auto* times = g->find("TIMES");
  if (times == nullptr || times->type != C3dType::Float) return;
  std::size_t n = times->element_count() / 2;
  if (const auto* used = g->find("USED"); used != nullptr && used->number()) {
    const double u = *used->number();
    if (u >= 0 && u < static_cast<double>(n)) n = static_cast<std::size_t>(u);
  }
  std::vector<std::string> labels;
  std::vector<std::string> contexts;
  if (const auto* p = g->find("LABELS")) labels = p->strings();
  if (const auto* p = g->find("CONTEXTS")) contexts = p->strings();
  for (std::size_t i = 0; i < n; ++i) {
    C3dEvent e;
    e.time = 60.0 * times->number(2 * i).value_or(0.0) + times->number(2 * i + 1).value_or(0.0);
    if (i < labels.size()) e.label = labels[i];
    if (i < contexts.size()) e.context = contexts[i];
    file.events.push_back(std::move(e));
  }
}

}  // namespace

void read_events(std::span<const std::byte> header, C3dFile& file) {
  read_header_events(header, file);
  read_group_events(file);
}

}  // namespace legik::c3d
