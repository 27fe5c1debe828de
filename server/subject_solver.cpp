#include "server/subject_solver.hpp"

#include <algorithm>
#include <stdexcept>

namespace legik::server {
namespace {

//! A subject's markers: the stream's own when the subject is the whole stream (`identity`), else
//! gathered by `index` into `buffer` (sized at the subject's creation; missing past the stream).
std::span<const Marker> subject_markers(bool identity, const std::vector<std::size_t>& index,
                                        std::span<const Marker> stream, std::vector<Marker>& buffer) noexcept {
  if (identity && stream.size() == index.size()) return stream;
  for (std::size_t k = 0; k < index.size(); ++k) {
    buffer[k] = index[k] < stream.size() ? stream[index[k]] : Marker::missing();
  }
  return buffer;
}

bool chain_unsolved(const ChainFrame& c) noexcept {
  return c.status == SolveStatus::InvalidInput && !c.calibrating;
}

SubjectState state_of(std::span<const ChainFrame> chains, std::size_t unsolved_run, std::size_t absent_after,
                      SubjectState previous) noexcept {
  if (std::any_of(chains.begin(), chains.end(), [](const ChainFrame& c) { return c.calibrating; })) {
    return SubjectState::Calibrating;
  }
  if (unsolved_run == 0) return SubjectState::Tracking;
  // A short dropout keeps the state it had (no announcement per occluded frame).
  return unsolved_run >= absent_after ? SubjectState::Absent : previous;
}

}  // namespace

SubjectSolver::SubjectSolver(const Trial& stream, SubjectSolverFactory factory, std::size_t absent_after,
                             SubjectNames names, bool always_split)
    : factory_(std::move(factory)), absent_after_(std::max<std::size_t>(absent_after, 1)), names_(std::move(names)) {
  const std::vector<Subject> subjects = find_subjects(stream);
  several_ = subjects.size() > 1 || (always_split && !subjects.empty() && !subjects.front().prefix.empty());
  stream_labels_ = stream.labels.size();
  std::string first_error;
  for (const Subject& s : subjects) {
    try {
      add(stream, s);
    } catch (const std::exception& e) {
      // With one subject the stream is unusable: say why exactly as the single solver does.
      if (!several_) throw;
      if (first_error.empty()) first_error = e.what();
      add_unmatched(s, e);
    }
  }
  if (chains_.empty()) {
    throw std::invalid_argument("no subject of " + stream.source + " can be solved: " + first_error);
  }
}

void SubjectSolver::add_unmatched(const Subject& subject, const std::exception& why) {
  const auto named = names_.find(subject.prefix);
  parts_.push_back(Part{subject.prefix, nullptr, {}, {}, {}, false, 0, {}, {}});
  subjects_.push_back(SubjectInfo{named != names_.end() ? named->second : subject.name, {}, SubjectState::Absent,
                                  subject.points.size()});
  notes_.push_back(std::string("unmatched: ") + why.what());
}

void SubjectSolver::add(const Trial& stream, Subject subject) {
  if (const auto named = names_.find(subject.prefix); named != names_.end()) subject.name = named->second;
  Part part;
  part.prefix = subject.prefix;
  std::string note;
  if (several_) {
    part.solver = factory_(subject_trial(stream, subject), subject.name, note);
    part.stream_index = subject.points;
  } else {
    // One subject: the labels as they are (prefix and all), as `legik solve` takes a one-subject file.
    part.solver = factory_(stream, subject.name, note);
    part.stream_index.resize(stream.labels.size());
    for (std::size_t k = 0; k < part.stream_index.size(); ++k) part.stream_index[k] = k;
    part.identity = true;
  }
  part.markers.assign(part.stream_index.size(), Marker::missing());
  part.out.resize(part.solver->chains().size());
  SubjectInfo info{subject.name, {},
                   part.solver->calibrating() ? SubjectState::Calibrating : SubjectState::Tracking, 0};
  for (std::size_t c = 0; c < part.solver->chains().size(); ++c) {
    ChainInfo chain = part.solver->chains()[c];
    chain.subject = subject.name;
    part.out[c].joint_count = chain.joints.size();
    info.chains.push_back(chains_.size());
    chains_.push_back(std::move(chain));
  }
  part.warm_markers = part.markers;
  part.warm_out = part.out;
  parts_.push_back(std::move(part));
  subjects_.push_back(std::move(info));
  notes_.push_back(std::move(note));
}

std::size_t SubjectSolver::add_subjects(const Trial& stream) {
  const std::vector<Subject> subjects = find_subjects(stream);
  if (!several_ && subjects.size() > 1) {
    // The first subject was taken with its labels as they are; a stream that turns out to have
    // several keeps it so (its stream indices are unchanged) and solves the new ones on their own.
    several_ = true;
  }
  std::size_t added = 0;
  for (const Subject& s : subjects) {
    const bool known = std::any_of(parts_.begin(), parts_.end(), [&](const Part& p) { return p.prefix == s.prefix; });
    if (known) continue;
    try {
      add(stream, s);
    } catch (const std::exception& e) {
      add_unmatched(s, e);
    }
    ++added;
  }
  stream_labels_ = stream.labels.size();
  if (added > 0) state_changed_ = true;
  return added;
}

void SubjectSolver::solve(std::span<const Marker> markers, std::vector<ChainFrame>& out) noexcept {
  std::size_t first = 0;
  for (std::size_t i = 0; i < parts_.size(); ++i) {
    Part& p = parts_[i];
    if (!p.solver) continue;
    p.solver->solve(subject_markers(p.identity, p.stream_index, markers, p.markers), p.out);
    const std::size_t n = std::min(p.out.size(), out.size() - std::min(out.size(), first));
    std::copy_n(p.out.begin(), n, out.begin() + static_cast<std::ptrdiff_t>(first));
    first += p.out.size();
    const bool unsolved = std::all_of(p.out.begin(), p.out.end(), chain_unsolved);
    p.unsolved_run = unsolved ? p.unsolved_run + 1 : 0;
    const SubjectState state = state_of(p.out, p.unsolved_run, absent_after_, subjects_[i].state);
    if (state != subjects_[i].state) {
      subjects_[i].state = state;
      state_changed_ = true;
    }
  }
}

void SubjectSolver::warm(std::span<const Marker> markers, std::vector<ChainFrame>& scratch) noexcept {
  (void)scratch;
  for (Part& p : parts_) {
    if (p.solver) p.solver->warm(subject_markers(p.identity, p.stream_index, markers, p.warm_markers), p.warm_out);
  }
}

void SubjectSolver::reset() noexcept {
  for (Part& p : parts_) {
    if (p.solver) p.solver->reset();
  }
}

bool SubjectSolver::calibrating() const noexcept {
  return std::any_of(parts_.begin(), parts_.end(), [](const Part& p) { return p.solver && p.solver->calibrating(); });
}

bool SubjectSolver::take_state_change() noexcept {
  const bool changed = state_changed_;
  state_changed_ = false;
  return changed;
}

}  // namespace legik::server
