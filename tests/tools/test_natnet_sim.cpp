// `legik natnet-sim` on loopback, read by tests/tools/natnet_py_client.py (a Python client with
// the handshake of NaturalPoint's sample): the frames it decodes equal the file's markers.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "protocol/c3d_file.hpp"
#include "protocol/subjects.hpp"
#include "protocol/trial.hpp"
#include "solver/synthetic_trial.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

//! Starts the emulator in the background (bounded by --max-frames and `timeout`) and returns
//! its command port, read from the ready file.
int start_sim(const std::string& args, const std::filesystem::path& ready) {
  const std::string command = "timeout 30 " + test::cli_path().string() + " natnet-sim " + args +
                              " --command-port 0 --data-port 0 --ready-file " + ready.string() +
                              " 2>/dev/null &";
  if (std::system(command.c_str()) != 0) return 0;
  for (int i = 0; i < 100; ++i) {
    std::ifstream in(ready);
    int port = 0;
    if (in >> port && port > 0) return port;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return 0;
}

std::vector<nlohmann::json> run_client(int port, int frames) {
  const std::string command = "timeout 30 python3 " LEGIK_TEST_SOURCE_DIR
                              "/tests/tools/natnet_py_client.py " +
                              std::to_string(port) + " " + std::to_string(frames);
  std::vector<nlohmann::json> lines;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return lines;
  std::array<char, 1 << 16> buf{};
  std::string line;
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), pipe) != nullptr) {
    line += buf.data();
    if (!line.empty() && line.back() == '\n') {
      lines.push_back(nlohmann::json::parse(line));
      line.clear();
    }
  }
  EXPECT_EQ(pclose(pipe), 0);
  return lines;
}

void expect_same_marker(const nlohmann::json& got, const Marker& want, const std::string& where) {
  for (int axis = 0; axis < 3; ++axis) {
    const double w = axis == 0 ? want.x : axis == 1 ? want.y : want.z;
    if (std::isnan(w)) {
      EXPECT_TRUE(got[axis].is_null() || std::isnan(got[axis].get<double>())) << where;
    } else {
      EXPECT_NEAR(got[axis].get<double>(), w, 1e-6 * std::max(1.0, std::abs(w))) << where;
    }
  }
}

//! Checks what the Python client printed: SERVERINFO, one marker set named `set_name` with the
//! trial's labels, and `frames` consecutive frames whose markers equal the trial's.
void expect_stream_equals(const std::vector<nlohmann::json>& lines, const Trial& trial,
                          const std::string& set_name, int frames_expected) {
  int frames = 0;
  bool model_seen = false;
  std::int64_t previous = -1;
  for (const auto& j : lines) {
    if (j.contains("server_info")) {
      EXPECT_EQ(j["server_info"]["natnet_version"], (std::vector<int>{3, 0, 0, 0}));
    } else if (j.contains("model_def")) {
      model_seen = true;
      ASSERT_EQ(j["model_def"].size(), 1U);
      EXPECT_EQ(j["model_def"][0]["name"], set_name);
      EXPECT_EQ(j["model_def"][0]["markers"].get<std::vector<std::string>>(), trial.labels);
    } else if (j.contains("frame")) {
      const auto& f = j["frame"];
      const std::int64_t number = f["frame_number"].get<std::int64_t>();
      if (previous >= 0) {
        EXPECT_EQ(number, previous + 1);
      }
      previous = number;
      const auto k = static_cast<std::size_t>((number - trial.first_frame) %
                                              static_cast<std::int64_t>(trial.frame_count));
      const auto& markers = f["marker_sets"][0]["markers"];
      ASSERT_EQ(markers.size(), trial.point_count());
      const auto want = trial.frame(k);
      for (std::size_t i = 0; i < want.size(); ++i) {
        expect_same_marker(markers[i], want[i], "frame " + std::to_string(number) + " marker " +
                                                    trial.labels[i]);
      }
      ++frames;
    }
  }
  EXPECT_TRUE(model_seen);
  EXPECT_EQ(frames, frames_expected);
}

TEST(NatNetSim, PythonClientHandshakeAndFramesEqualTheFile) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto file = data / "trc/btk/Gait.trc";
  const Trial trial = load_trial(file);
  const auto dir = test::scratch_dir("natnet_sim_py");
  const int port = start_sim(file.string() + " --rate 200 --loop --max-frames 600", dir / "ready");
  ASSERT_GT(port, 0) << "natnet-sim did not start";
  expect_stream_equals(run_client(port, 20), trial, "Gait", 20);
}

TEST(NatNetSim, ServesTheSyntheticTrialByName) {
  SynthOptions synth;  // what `natnet-sim synthetic` documents: 20 s, 100 Hz, 1 mm noise, seed 1
  synth.seconds = 20.0;
  synth.rate = 100.0;
  synth.noise_mm = 1.0;
  synth.seed = 1;
  const Trial trial = make_synthetic_trial(synth);
  const auto dir = test::scratch_dir("natnet_sim_synthetic");
  const int port = start_sim("synthetic --rate 200 --loop --max-frames 600", dir / "ready");
  ASSERT_GT(port, 0) << "natnet-sim did not start";
  expect_stream_equals(run_client(port, 20), trial, "synthetic", 20);
}

//! Two people: the synthetic walk as A, and again as B 1.5 m along x, written as `legik combine`
//! would; returns the file read back (its float positions are what the emulator serves).
Trial write_two_subjects(const std::filesystem::path& path) {
  SynthOptions synth;
  synth.seconds = 4.0;
  synth.rate = 100.0;
  synth.seed = 1;
  const Trial one = make_synthetic_trial(synth);
  const std::vector<SubjectPart> parts{{&one, "A"}, {&one, "B", Marker{1.5, 0, 0}}};
  write_c3d(c3d_from_trial(combine_subjects(parts)), path);
  return load_trial(path);
}

std::vector<nlohmann::json> of_kind(const std::vector<nlohmann::json>& lines, const char* kind) {
  std::vector<nlohmann::json> out;
  for (const auto& j : lines) {
    if (j.contains(kind)) out.push_back(j[kind]);
  }
  return out;
}

std::vector<std::string> set_names(const nlohmann::json& sets) {
  std::vector<std::string> names;
  for (const auto& s : sets) names.push_back(s["name"]);
  return names;
}

//! Checks one streamed set against the file's markers of that subject (prefix "A:" ...).
void expect_set_equals(const nlohmann::json& set, const Trial& trial, std::int64_t number,
                       const Subject& subject) {
  const auto want = trial.frame(static_cast<std::size_t>(number) % trial.frame_count);
  ASSERT_EQ(set["markers"].size(), subject.points.size());
  for (std::size_t i = 0; i < subject.points.size(); ++i) {
    expect_same_marker(set["markers"][i], want[subject.points[i]],
                       "frame " + std::to_string(number) + " " + trial.labels[subject.points[i]]);
  }
}

TEST(NatNetSim, ServesOneMarkerSetPerSubjectPlusAll) {
  const auto dir = test::scratch_dir("natnet_sim_subjects");
  const Trial trial = write_two_subjects(dir / "two.c3d");
  const auto subjects = find_subjects(trial);
  ASSERT_EQ(subjects.size(), 2U);
  const int port = start_sim((dir / "two.c3d").string() + " --rate 200 --loop --max-frames 600 --first-frame 0",
                             dir / "ready");
  ASSERT_GT(port, 0) << "natnet-sim did not start";
  const auto lines = run_client(port, 20);
  const auto models = of_kind(lines, "model_def");
  ASSERT_EQ(models.size(), 1U);
  EXPECT_EQ(set_names(models[0]), (std::vector<std::string>{"A", "B", "all"}));
  const auto a = subject_trial(trial, subjects[0]);
  EXPECT_EQ(models[0][0]["markers"].get<std::vector<std::string>>(), a.labels) << "names without the prefix";
  EXPECT_EQ(models[0][2]["markers"].size(), trial.labels.size());
  EXPECT_EQ(models[0][2]["markers"][0], "A_" + a.labels[0]);
  const auto frames = of_kind(lines, "frame");
  ASSERT_EQ(frames.size(), 20U);
  for (const auto& f : frames) {
    ASSERT_EQ(set_names(f["marker_sets"]), (std::vector<std::string>{"A", "B", "all"}));
    const auto number = f["frame_number"].get<std::int64_t>();
    expect_set_equals(f["marker_sets"][0], trial, number, subjects[0]);
    expect_set_equals(f["marker_sets"][1], trial, number, subjects[1]);
  }
}

// B's asset appears 2 s into the stream (late enough for a client started on a loaded machine):
// frames before carry A and all only; the frame it appears in says the models changed, and the
// client's new request gets B's set.
TEST(NatNetSim, SubjectAppearsLaterWithNewModelDefinitions) {
  const auto dir = test::scratch_dir("natnet_sim_appears");
  const Trial trial = write_two_subjects(dir / "two.c3d");
  const auto subjects = find_subjects(trial);
  const int port = start_sim((dir / "two.c3d").string() +
                                 " --rate 200 --loop --max-frames 1600 --first-frame 0 --subject-appears B:2",
                             dir / "ready");
  ASSERT_GT(port, 0) << "natnet-sim did not start";
  const auto lines = run_client(port, 500);
  bool flagged = false;
  bool new_model_after_flag = false;
  std::size_t with_b = 0;
  std::size_t without_b = 0;
  for (const auto& j : lines) {
    if (j.contains("model_def")) {
      if (!flagged) {
        EXPECT_EQ(set_names(j["model_def"]), (std::vector<std::string>{"A", "all"}));
      } else {
        EXPECT_EQ(set_names(j["model_def"]), (std::vector<std::string>{"A", "B", "all"}));
        new_model_after_flag = true;
      }
      continue;
    }
    if (!j.contains("frame")) continue;
    const auto& f = j["frame"];
    const auto number = f["frame_number"].get<std::int64_t>();
    const bool models_changed = (f["params"].get<int>() & 0x02) != 0;
    EXPECT_EQ(models_changed, number == 400) << "frame " << number;
    flagged = flagged || models_changed;
    if (number < 400) {
      EXPECT_EQ(set_names(f["marker_sets"]), (std::vector<std::string>{"A", "all"})) << number;
      ++without_b;
    } else {
      ASSERT_EQ(set_names(f["marker_sets"]), (std::vector<std::string>{"A", "B", "all"})) << number;
      expect_set_equals(f["marker_sets"][1], trial, number, subjects[1]);
      ++with_b;
    }
  }
  EXPECT_TRUE(flagged) << "the frame B appears in was received";
  EXPECT_TRUE(new_model_after_flag);
  EXPECT_GT(without_b, 0U);
  EXPECT_GT(with_b, 0U);
}

// B is not seen from 2 s for 0.5 s: its set members are at the origin and out of the labeled
// list (as Motive streams unseen markers); A is untouched; B comes back.
TEST(NatNetSim, SubjectVanishesForAWhile) {
  const auto dir = test::scratch_dir("natnet_sim_vanishes");
  const Trial trial = write_two_subjects(dir / "two.c3d");
  const auto subjects = find_subjects(trial);
  const int port = start_sim((dir / "two.c3d").string() +
                                 " --rate 200 --loop --max-frames 1600 --first-frame 0 "
                                 "--subject-vanishes B:2:0.5",
                             dir / "ready");
  ASSERT_GT(port, 0) << "natnet-sim did not start";
  const auto frames = of_kind(run_client(port, 600), "frame");
  std::size_t hidden = 0;
  std::size_t back = 0;
  for (const auto& f : frames) {
    const auto number = f["frame_number"].get<std::int64_t>();
    ASSERT_EQ(set_names(f["marker_sets"]), (std::vector<std::string>{"A", "B", "all"}));
    expect_set_equals(f["marker_sets"][0], trial, number, subjects[0]);
    std::size_t b_labeled = 0;
    for (const auto& m : f["labeled_markers"]) b_labeled += (m["id"].get<std::int64_t>() >> 16) == 2 ? 1 : 0;
    if (number >= 400 && number < 500) {
      for (const auto& m : f["marker_sets"][1]["markers"]) {
        EXPECT_EQ(m, nlohmann::json::parse("[0.0, 0.0, 0.0]")) << "frame " << number;
      }
      EXPECT_EQ(b_labeled, 0U) << "frame " << number;
      ++hidden;
    } else {
      expect_set_equals(f["marker_sets"][1], trial, number, subjects[1]);
      EXPECT_GT(b_labeled, 0U) << "frame " << number;
      back += number >= 500 ? 1 : 0;
    }
  }
  EXPECT_GT(hidden, 50U);
  EXPECT_GT(back, 0U);
}

//! Runs the CLI and returns its exit code and what it wrote to stderr.
std::pair<int, std::string> run_cli(const std::string& args) {
  const std::string command = "timeout 20 " + test::cli_path().string() + " natnet-sim " + args +
                              " --command-port 0 --data-port 0 --max-frames 1 2>&1 >/dev/null";
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return {-1, out};
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), pipe) != nullptr) out += buf.data();
  const int status = pclose(pipe);
  return {WEXITSTATUS(status), out};
}

TEST(NatNetSim, RejectsBadSubjectScriptsNamingTheValue) {
  const auto dir = test::scratch_dir("natnet_sim_bad_scripts");
  write_two_subjects(dir / "two.c3d");
  const std::string two = (dir / "two.c3d").string();
  const std::vector<std::pair<std::string, std::string>> cases{
      {two + " --subject-appears C:1", "--subject-appears C: no such subject in the recording (its subjects: A, B)"},
      {two + " --subject-appears B:-1", "--subject-appears 'B:-1': SECONDS must be 0 or more"},
      {two + " --subject-appears B", "--subject-appears 'B': expected NAME:SECONDS"},
      {two + " --subject-appears B:soon", "--subject-appears 'B:soon': SECONDS 'soon' is not a number"},
      {two + " --subject-vanishes B:1", "--subject-vanishes 'B:1': expected NAME:START:DURATION"},
      {two + " --subject-vanishes B:1:0", "--subject-vanishes 'B:1:0': DURATION must be more than 0"},
      {two + " --subject-vanishes B:-2:1", "--subject-vanishes 'B:-2:1': START must be 0 or more"},
      {two + " --subject-vanishes X:1:1", "--subject-vanishes X: no such subject"},
      {"synthetic --subject-appears B:1", "--subject-appears B: the recording has no named subjects"},
  };
  for (const auto& [args, message] : cases) {
    const auto [code, err] = run_cli(args);
    EXPECT_EQ(code, 2) << args;
    EXPECT_NE(err.find(message), std::string::npos) << args << "\n" << err;
  }
  // Each option takes one value, so FILE may follow them.
  EXPECT_EQ(run_cli("--subject-appears B:0.5 --subject-vanishes A:0:1 --subject-vanishes A:2:1 " + two).first, 0);
}

//! Multicast stays inside a private network namespace of its own (lo only, group routed to lo):
//! natnet-sim sends to the group, `legik natnet listen` (NatNetClient) joins it on lo.
TEST(NatNetSim, MulticastInsideAPrivateNetworkNamespace) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  if (std::system("unshare -n true 2>/dev/null") != 0) {
    GTEST_SKIP() << "cannot create a network namespace here (needs unshare -n): multicast not run";
  }
  const auto dir = test::scratch_dir("natnet_sim_multicast");
  const std::string cli = test::cli_path().string();
  const std::string ready = (dir / "ready").string();
  const std::string out = (dir / "frames.jsonl").string();
  const std::string script =
      "ip link set lo up && ip link set lo multicast on && ip route add 239.0.0.0/8 dev lo || "
      "exit 9; (timeout 20 " + cli + " natnet-sim " + (data / "trc/btk/Gait.trc").string() +
      " --command-port 0 --data-port 0 --multicast 239.255.42.99 --rate 200 --loop "
      "--max-frames 1000 --ready-file " + ready + " 2>/dev/null &); "
      "for i in $(seq 50); do [ -s " + ready + " ] && break; sleep 0.1; done; "
      "P=$(cut -d' ' -f1 " + ready + "); D=$(cut -d' ' -f2 " + ready + "); " + cli +
      " natnet listen --command-port $P --multicast 239.255.42.99 --data-port $D --count 20 "
      "--timeout 10 --json > " + out + " 2>/dev/null";
  const std::string script_file = (dir / "multicast.sh").string();
  std::ofstream(script_file) << script << "\n";
  const std::string command = "timeout 40 unshare -n sh " + script_file;
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  std::ifstream in(out);
  std::string line;
  int frames = 0;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j["message"], "frame_of_data");
    EXPECT_EQ(j["marker_sets"][0]["name"], "Gait");
    ++frames;
  }
  EXPECT_EQ(frames, 20);
}

TEST(NatNetSim, RejectsNonLoopbackAndBadOptions) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const std::string base = test::cli_path().string() + " natnet-sim " +
                           (data / "trc/btk/Gait.trc").string() + " --max-frames 1";
  EXPECT_EQ(WEXITSTATUS(std::system((base + " --local 0.0.0.0 2>/dev/null").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(std::system((base + " --natnet-version 7.1 2>/dev/null").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(std::system((base + " --multicast 10.0.0.1 --command-port 0 --data-port 0 "
                                            "2>/dev/null").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(std::system((test::cli_path().string() +
                                     " natnet-sim /nonexistent.trc 2>/dev/null").c_str())), 2);
}

}  // namespace
}  // namespace legik
