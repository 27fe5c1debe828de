#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "config/chain_config.hpp"

namespace legik {

//! A chain whose joints are bound to the points of one trial (resolved once, never per frame).
struct ResolvedChain {
  std::string name;                                  //!< "left" or "right"
  std::vector<std::size_t> points;                   //!< point index per joint, root first
  std::vector<std::string> labels;                   //!< point label per joint
  std::vector<std::optional<JointConstraint>> limits;  //!< per joint, aligned with `points`
};

//! Where a chain came from, for messages: e.g. {"--joints-left", "--joints-constraints-left"}
//! or {"/chains/left/joints", "/chains/left/constraints"}.
struct ChainOrigin {
  std::string joints;
  std::string constraints;
};

//! Binds `spec` to `labels` (the trial's point labels; `source` names the file in messages).
//! Unknown labels, out-of-range indices, a joint given twice, fewer than 2 joints and a
//! constraint on a joint outside the chain throw ConfigError with the origin as path.
[[nodiscard]] ResolvedChain resolve_chain(std::string name, const ChainSpec& spec,
                                          const std::vector<std::string>& labels,
                                          const ChainOrigin& origin, std::string_view source);

}  // namespace legik
