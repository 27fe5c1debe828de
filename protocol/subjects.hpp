#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/trial.hpp"

namespace legik {

//! One person in a recording: the points whose labels carry its prefix. Vicon Nexus and Motive
//! write several people into one file as "Name:LABEL"; a file without prefixes is one subject with
//! name "" and prefix "" (today's single-subject behaviour).
struct Subject {
  std::string name;                 //!< SUBJECTS:NAMES entry, else the prefix without ':'; "" unnamed
  std::string prefix;               //!< label prefix including the ':' ("Matt:"), "" for none
  std::vector<std::size_t> points;  //!< indices into Trial::labels, file order
};

//! The subjects of a trial, in the order their first label appears. Labels group by their prefix
//! (everything up to and including the last ':'); a group whose prefix SUBJECTS:LABEL_PREFIXES
//! declares takes the declared name. Labels without a prefix in a file that also has prefixed
//! ones form their own unnamed subject (often unlabelled or calibration-object markers): callers
//! report it rather than drop it silently. Never empty unless the trial has no labels.
[[nodiscard]] std::vector<Subject> find_subjects(const Trial& trial);

//! The trial of one subject: its points only, labels without the prefix, everything else
//! (rate, frames, units, warnings) as in `trial`, declared_subjects empty.
[[nodiscard]] Trial subject_trial(const Trial& trial, const Subject& subject);

//! The label prefix of the subject named `name` in a recording of several people: "A" -> "A:"
//! (as `legik combine` and a NatNet stream's marker sets write them); "" for the unnamed subject.
[[nodiscard]] std::string subject_prefix(std::string_view name);

//! Appends the label of a solved point as `legik solve` and `legikd --record` name them:
//! prefix + base + suffix ("A:" "LKNE" "_fabrik" -> "A:LKNE_fabrik"); a label `out` has already
//! gets a number after the base ("LASI2_fabrik": both chains may use the same point).
void push_solved_label(std::vector<std::string>& out, std::string_view prefix, std::string_view base,
                       std::string_view suffix);

//! One part of a combined recording (for test recordings of several people and natnet-sim).
struct SubjectPart {
  const Trial* trial = nullptr;
  std::string name;               //!< the subject's name; its labels become "name:LABEL"
  Marker offset{0.0, 0.0, 0.0};   //!< added to every valid marker (metres)
  std::size_t frame_shift = 0;    //!< the part's frame 0 lands on combined frame frame_shift
};

//! Several trials as one recording of several subjects: labels "name:LABEL", markers offset and
//! shifted in time (missing outside a part's frames), SUBJECTS declared. Every part must have
//! the same rate and a distinct, non-empty name without ':'; throws std::invalid_argument naming
//! what is wrong otherwise.
[[nodiscard]] Trial combine_subjects(std::span<const SubjectPart> parts);

}  // namespace legik
