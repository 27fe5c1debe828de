#pragma once

// The bone model (solver/bone_model.hpp) fed from published frames: what every avatar output
// (VMC, the NatNet server) poses its bones from. Turns one subject's two leg chains of each frame
// into the bone frame (right-handed, +Y up, metres) and poses the bones. io_context thread only.

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "server/stream_types.hpp"
#include "solver/bone_model.hpp"

namespace legik::server {

//! One subject's chains: StreamInfo::chains[first, first + count) (a subject's chains are
//! contiguous).
struct SubjectChains {
  std::string name;  //!< ChainInfo::subject ("" for the one unnamed subject)
  std::size_t first = 0;
  std::size_t count = 0;
};

//! The subjects of `chains` in stream order, grouped by ChainInfo::subject: one subject "" for
//! an unprefixed stream, none for no chains.
[[nodiscard]] std::vector<SubjectChains> subjects_of(const std::vector<ChainInfo>& chains);

//! The subject named `name`; nullptr when there is none.
[[nodiscard]] const SubjectChains* find_subject(const std::vector<SubjectChains>& subjects,
                                                std::string_view name) noexcept;

//! "A, B" (an unnamed subject as "(unnamed)"): for messages that list the subjects.
[[nodiscard]] std::string subject_list(const std::vector<SubjectChains>& subjects);

class StreamBones {
 public:
  //! Poses `subject`'s chains of `chains` (their roles give the bones); throws
  //! std::invalid_argument naming `output` (and the subject, when named) when they are not two
  //! legs with a knee. `to_bone_frame` turns the published positions (output axes) into the
  //! bone frame.
  StreamBones(const std::vector<ChainInfo>& chains, const SubjectChains& subject, const Mat3& to_bone_frame,
              std::string_view output);
  //! The stream's first subject (a single-subject stream's two chains).
  StreamBones(const std::vector<ChainInfo>& chains, const Mat3& to_bone_frame, std::string_view output);

  //! Poses every bone from the subject's chains of `frame` (a chain is solved unless its status
  //! is InvalidInput; a chain the frame lacks is not). Never allocates.
  const BoneFrame& update(const FrameRecord& frame) noexcept;
  [[nodiscard]] const BoneFrame& bones() const noexcept { return bones_; }
  [[nodiscard]] const BoneModel& model() const noexcept { return model_; }
  //! The subject's first chain in StreamInfo::chains.
  [[nodiscard]] std::size_t first_chain() const noexcept { return first_; }

 private:
  BoneModel model_;
  Mat3 to_bone_frame_;
  std::size_t first_ = 0;
  std::array<JointArray<Vec3>, 2> joints_{};
  BoneFrame bones_{};
};

}  // namespace legik::server
