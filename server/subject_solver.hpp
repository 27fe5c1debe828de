#pragma once

// Several people in one stream: the subjects of the stream's labels (protocol/subjects.hpp:
// "Name:LABEL" prefixes, NatNet marker sets as "Set:LABEL"), each solved on its own by a
// FrameSolver of its own (marker-protocol match, leg model, calibration, warm start). The chains
// of every subject are concatenated, each subject's contiguous and tagged with its name; a
// subject found later (a new asset in a NatNet model definition) is appended without touching
// the others' state.

#include <cstddef>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "protocol/subjects.hpp"
#include "protocol/trial.hpp"
#include "server/frame_solver.hpp"

namespace legik::server {

//! Builds one subject's solver from its trial (labels without the prefix when the stream has
//! several subjects, rate, and frames for a replay) and its name. Throws (ConfigError,
//! std::invalid_argument) naming why the subject cannot be solved; `note` receives the marker set
//! used and why.
using SubjectSolverFactory = std::function<std::unique_ptr<FrameSolver>(const Trial& subject, const std::string& name,
                                                                        std::string& note)>;

//! Names the config gives subjects, by label prefix ("p1:" -> "Patient"); others keep theirs.
using SubjectNames = std::map<std::string, std::string>;

class SubjectSolver final : public FrameSolver {
 public:
  //! Finds the subjects of `stream` and builds a solver for each. A subject the factory cannot
  //! solve is kept as unmatched (no chains, reported in subjects()) unless no subject can be
  //! solved: then the first subject's error is thrown. `absent_after` frames of a subject with
  //! every chain unsolved make it absent (one solved frame makes it tracking again).
  //! `always_split`: a single prefixed subject is also solved on its labels without the prefix
  //! (a NatNet stream, whose "Set:" prefixes are legikd's); else, as `legik solve` takes a
  //! one-subject file, on its labels as they are.
  SubjectSolver(const Trial& stream, SubjectSolverFactory factory, std::size_t absent_after = 30,
                SubjectNames names = {}, bool always_split = false);

  [[nodiscard]] const std::vector<ChainInfo>& chains() const noexcept override { return chains_; }
  void solve(std::span<const Marker> markers, std::vector<ChainFrame>& out) noexcept override;
  void reset() noexcept override;
  //! Each subject's warm() on its own markers; the subjects' states (absent runs) are untouched.
  void warm(std::span<const Marker> markers, std::vector<ChainFrame>& scratch) noexcept override;
  //! True while any subject collects its live calibration.
  [[nodiscard]] bool calibrating() const noexcept override;

  //! Every subject with its chains and its state after the last solve.
  [[nodiscard]] const std::vector<SubjectInfo>& subjects() const noexcept { return subjects_; }
  //! True once when a subject changed state since the last call.
  [[nodiscard]] bool take_state_change() noexcept;
  //! Subjects of `stream` (the same labels, maybe more appended) that are not solved yet are
  //! added, their chains appended; existing subjects keep their solver and state. Returns how
  //! many were added. Not on the frame path: allocates.
  std::size_t add_subjects(const Trial& stream);
  //! Per subject: the marker set used and why, or why it is unmatched.
  [[nodiscard]] const std::vector<std::string>& notes() const noexcept { return notes_; }

 private:
  struct Part {
    std::string prefix;                      //!< label prefix of the subject ("" for none)
    std::unique_ptr<FrameSolver> solver;     //!< null: unmatched
    std::vector<std::size_t> stream_index;   //!< subject label k -> stream marker index
    std::vector<Marker> markers;             //!< the subject's markers, reused every frame
    std::vector<ChainFrame> out;             //!< the subject's chains, reused every frame
    bool identity = false;                   //!< stream_index is 0..n-1 over every stream label
    std::size_t unsolved_run = 0;            //!< consecutive frames with every chain unsolved
    std::vector<Marker> warm_markers;        //!< warm()'s own copies of markers and out
    std::vector<ChainFrame> warm_out;
  };

  void add(const Trial& stream, Subject subject);
  void add_unmatched(const Subject& subject, const std::exception& why);

  SubjectSolverFactory factory_;
  std::size_t absent_after_;
  SubjectNames names_;
  std::size_t stream_labels_ = 0;
  bool several_ = false;
  std::vector<Part> parts_;
  std::vector<ChainInfo> chains_;
  std::vector<SubjectInfo> subjects_;
  std::vector<std::string> notes_;
  bool state_changed_ = false;
};

}  // namespace legik::server
