#pragma once

// The thesis's command-line chain syntax (Appendix A), parsed strictly:
//   --joints-left={j;j;j;j}
//   --joints-constraints-left={j->[up,down,left,right];j->[up,down,left,right]}
// Joints are separated by ';', angles by ',', a joint and its angles by "->"; the braces and
// brackets are required. A joint is a 0-based point index or a point label (labels may contain
// spaces, dots and colons, but none of ; , { } [ ] or "->").

#include <string_view>
#include <vector>

#include "config/chain_config.hpp"

namespace legik {

//! Parses "{j;j;...}" in the order given. Throws ConfigError whose path is `option` and whose
//! message says what was expected at which (1-based) character.
[[nodiscard]] std::vector<JointRef> parse_joint_list(std::string_view text, std::string_view option);

//! Parses "{j->[up,down,left,right];...}" (degrees, each within [0, 180]); "{}" is no constraint.
[[nodiscard]] std::vector<JointConstraint> parse_joint_constraints(std::string_view text,
                                                                   std::string_view option);

}  // namespace legik
