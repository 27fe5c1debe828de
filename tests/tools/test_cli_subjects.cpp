// Several people in one recording, offline: `legik combine` builds a two-person recording from
// two real single-person trials (one offset and time-shifted); `legik solve`, `bench` and
// `inspect` then treat each person on its own, and each one's errors equal its own trial's.
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "protocol/c3d_file.hpp"
#include "protocol/subjects.hpp"
#include "tests/support/run_cli.hpp"
#include "tests/support/test_data.hpp"

namespace legik {
namespace {

using test::run_cli;

struct Pair {
  std::filesystem::path dir;
  std::string a;
  std::string b;
  std::string combined;
};

//! PiG_Motion-FlatFoot-Full as A, PiG_Motion3_FF as B 3 m away and 0.5 s later (both 100 Hz).
Pair make_pair(const std::filesystem::path& data, const std::string& name) {
  Pair p;
  p.dir = test::scratch_dir(name);
  p.a = (data / "c3d/btk/PiG/PiG_Motion-FlatFoot-Full.c3d").string();
  p.b = (data / "c3d/btk/PiG/PiG_Motion3_FF.c3d").string();
  p.combined = (p.dir / "two.c3d").string();
  const auto r = run_cli({"combine", p.combined, p.a, p.b, "--names", "A,B", "--offset", "0,0,0,3,1,0", "--shift",
                          "0,0.5"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return p;
}

nlohmann::json solve(const Pair& p, const std::string& in, const std::string& tag,
                     const std::vector<std::string>& extra) {
  std::vector<std::string> args{"solve", in, (p.dir / (tag + ".c3d")).string(), "--results",
                                (p.dir / tag).string(), "--quiet"};
  args.insert(args.end(), extra.begin(), extra.end());
  const auto r = run_cli(args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return nlohmann::json::parse(test::read_file(p.dir / tag / "summary.json"));
}

//! Every compared point's mean, p95 and max agree to 0.1 mm, over the same number of solved frames
//! (the combined recording also evaluates the frames where that person is absent: missing input).
void expect_same_errors(const nlohmann::json& combined, const nlohmann::json& alone, const std::string& who) {
  EXPECT_EQ(combined["frames_solved"], alone["frames_solved"]) << who;
  ASSERT_FALSE(alone["joints"].empty()) << who;
  for (const auto& [joint, stats] : alone["joints"].items()) {
    ASSERT_TRUE(combined["joints"].contains(joint)) << who << " " << joint;
    EXPECT_EQ(combined["joints"][joint]["magnitude_m"]["count"], stats["magnitude_m"]["count"]) << who << " " << joint;
    for (const char* q : {"mean", "p95", "max"}) {
      EXPECT_NEAR(combined["joints"][joint]["magnitude_m"][q].get<double>(), stats["magnitude_m"][q].get<double>(),
                  1e-4)
          << who << " " << joint << " " << q;
    }
  }
}

TEST(CliSubjects, EachPersonOfATwoPersonRecordingSolvesAsItsOwnTrial) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const Pair p = make_pair(data, "cli_subjects_solve");
  // The default model (auto: tracked here) and the thesis model with its prior.
  for (const std::vector<std::string>& model : {std::vector<std::string>{},
                                                std::vector<std::string>{"--model", "thesis", "--variant", "prior"}}) {
    const std::string tag = model.empty() ? "auto" : "prior";
    const auto both = solve(p, p.combined, tag + "_both", model);
    const auto a = solve(p, p.a, tag + "_a", model);
    const auto b = solve(p, p.b, tag + "_b", model);
    ASSERT_EQ(both["subjects"].size(), 2U);
    EXPECT_TRUE(both["skipped_subjects"].empty());
    EXPECT_EQ(both["subjects"][0]["subject"], "A");
    EXPECT_EQ(both["subjects"][1]["subject"], "B");
    EXPECT_EQ(both["subjects"][0]["model"], a["model"]);
    expect_same_errors(both["subjects"][0], a, tag + " A");
    expect_same_errors(both["subjects"][1], b, tag + " B");
  }
  // The solved points keep the subject prefix; B's are missing before it starts (0.5 s = 50 frames).
  const C3dFile out = read_c3d(p.dir / "auto_both.c3d", {.analog = false});
  const auto labels = out.point_labels();
  const auto index = [&](const std::string& l) {
    const auto it = std::find(labels.begin(), labels.end(), l);
    return it == labels.end() ? labels.size() : static_cast<std::size_t>(it - labels.begin());
  };
  ASSERT_LT(index("A:LKNE_est_fabrik"), labels.size());
  const std::size_t bk = index("B:LKNE_est_fabrik");
  ASSERT_LT(bk, labels.size());
  EXPECT_LT(out.sample(10, bk).residual, 0.0F);
  // Each CSV gains a leading subject column; rows of both people follow one header.
  const std::string csv = test::read_file(p.dir / "auto_both" / "summary.csv");
  EXPECT_EQ(csv.rfind("subject,kind,name,", 0), 0U);
  EXPECT_NE(csv.find("\nA,point,"), std::string::npos);
  EXPECT_NE(csv.find("\nB,point,"), std::string::npos);
  EXPECT_EQ(csv.find("\nB,kind,"), std::string::npos);
}

TEST(CliSubjects, APersonWhoseMarkersNothingMatchesIsReportedNotFatal) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto dir = test::scratch_dir("cli_subjects_partial");
  const Trial walk = load_trial(data / "c3d/btk/PiG/PiG_Motion3_FF.c3d");
  Trial props;  // a prop with three markers, no legs
  props.rate = walk.rate;
  props.frame_count = 20;
  props.labels = {"Tip", "Base", "Side"};
  props.markers.assign(props.frame_count * props.labels.size(), Marker{0.1, 0.2, 0.3});
  const SubjectPart parts[] = {{&walk, "Walker"}, {&props, "Wand"}};
  write_c3d(c3d_from_trial(combine_subjects(parts)), dir / "mixed.c3d");
  const auto r = run_cli({"solve", (dir / "mixed.c3d").string(), (dir / "out.c3d").string(), "--results",
                          (dir / "res").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("subject Wand skipped: no marker-set preset matches"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(test::read_file(dir / "res" / "summary.json"));
  EXPECT_EQ(j["subject"], "Walker");  // one person solved: the single-subject summary
  ASSERT_EQ(j["skipped_subjects"].size(), 1U);
  EXPECT_EQ(j["skipped_subjects"][0]["subject"], "Wand");
  // Nobody solvable is an error naming each subject and why.
  const SubjectPart only_props[] = {{&props, "Wand"}, {&props, "Stick"}};
  write_c3d(c3d_from_trial(combine_subjects(only_props)), dir / "props.c3d");
  const auto none = run_cli({"solve", (dir / "props.c3d").string(), (dir / "out2.c3d").string(), "--results",
                             (dir / "res2").string(), "--quiet"});
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("no subject of"), std::string::npos) << none.err;
  EXPECT_NE(none.err.find("subject Stick:"), std::string::npos) << none.err;
}

TEST(CliSubjects, BenchAndInspectListEveryPerson) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const Pair p = make_pair(data, "cli_subjects_bench");
  const auto r = run_cli({"bench", p.combined, "--algorithms", "fabrik", "--variants", "prior", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = nlohmann::json::parse(r.out)["results"];
  std::vector<std::string> subjects;
  for (const auto& row : rows) subjects.push_back(row["subject"]);
  EXPECT_EQ(std::count(subjects.begin(), subjects.end(), "A"), 2);  // thesis prior + tracked
  EXPECT_EQ(std::count(subjects.begin(), subjects.end(), "B"), 2);
  const auto table = run_cli({"bench", p.combined, "--algorithms", "fabrik", "--variants", "prior"});
  EXPECT_NE(table.out.find("| two.c3d (B) | tracked |"), std::string::npos) << table.out;
  const auto inspect = run_cli({"inspect", p.combined});
  ASSERT_EQ(inspect.exit_code, 0) << inspect.err;
  EXPECT_NE(inspect.out.find("subjects:\n  A\tprefix 'A:'"), std::string::npos) << inspect.out;
  EXPECT_NE(inspect.out.find("subject B: marker protocol: plug-in-gait"), std::string::npos) << inspect.out;
}

TEST(CliSubjects, CombineRefusesInputsThatCannotBeOneRecording) {
  LEGIK_TEST_DATA_OR_SKIP(data);
  const auto dir = test::scratch_dir("cli_subjects_combine");
  const std::string a = (data / "c3d/btk/PiG/PiG_Motion3_FF.c3d").string();
  const std::string fast = (data / "c3d/btk/others/shd01.c3d").string();  // 250 Hz
  const std::string out = (dir / "x.c3d").string();
  const auto names = run_cli({"combine", out, a, a, "--names", "A"});
  EXPECT_EQ(names.exit_code, 2);
  EXPECT_NE(names.err.find("--names: 1 names for 2 inputs"), std::string::npos) << names.err;
  const auto rate = run_cli({"combine", out, a, fast, "--names", "A,B"});
  EXPECT_EQ(rate.exit_code, 2);
  EXPECT_NE(rate.err.find("Hz"), std::string::npos) << rate.err;
  const auto same = run_cli({"combine", out, a, a, "--names", "A,A"});
  EXPECT_EQ(same.exit_code, 2);
  EXPECT_NE(same.err.find("twice"), std::string::npos) << same.err;
  const auto shift = run_cli({"combine", out, a, a, "--names", "A,B", "--shift", "0,-1"});
  EXPECT_EQ(shift.exit_code, 2);
  EXPECT_NE(shift.err.find("--shift"), std::string::npos) << shift.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace legik
