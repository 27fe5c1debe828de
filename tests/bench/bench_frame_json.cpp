// The `frame` message's serialisation (server/result_json.cpp), the part of rx -> first send
// that is not the solve: a two-leg thesis frame with full-precision doubles (as solved frames
// have), for the default subscription and for one that adds the segment orientations.
//
// Run: build/release/tests/bench/bench_frame_json [--benchmark_repetitions=5]
#include <random>

#include <benchmark/benchmark.h>

#include "server/result_json.hpp"
#include "server/subscription.hpp"
#include "tests/server/stream_fixture.hpp"

namespace {

using legik::server::FrameRecord;

FrameRecord solved_like_frame() {
  FrameRecord f = legik::test::sample_frame(12345);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-1.5, 1.5);
  for (auto& c : f.chains) {
    for (std::size_t j = 0; j < c.joint_count; ++j) {
      c.pos[j] = legik::Vec3(pos(rng), pos(rng), pos(rng));
      c.measured[j] = c.pos[j] + legik::Vec3(pos(rng), pos(rng), pos(rng)) * 0.01;
      c.quat[j] = legik::Quat(pos(rng), pos(rng), pos(rng), pos(rng)).normalized();
    }
    c.residual_m = 3.1e-7;
  }
  f.solve_us = 6.2346;
  f.total_us = 9.8767;
  return f;
}

void write_frame(benchmark::State& state, const legik::server::Subscription& sub) {
  const auto info = legik::test::two_chain_stream();
  const FrameRecord f = solved_like_frame();
  legik::server::FrameWriter w;
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string_view text = w.write(f, info, sub);
    benchmark::DoNotOptimize(text.data());
    bytes = text.size();
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}

void BM_FrameDefaultFields(benchmark::State& state) {
  write_frame(state, legik::server::default_subscription(legik::test::two_chain_stream()));
}
BENCHMARK(BM_FrameDefaultFields);

void BM_FrameWithOrientations(benchmark::State& state) {
  const auto info = legik::test::two_chain_stream();
  std::string error;
  const auto sub = legik::server::parse_subscribe(
      R"({"op":"subscribe","fields":["pos","measured","err_m","quat_xyzw"]})", info, error);
  if (!sub) {
    state.SkipWithError(error.c_str());
    return;
  }
  write_frame(state, *sub);
}
BENCHMARK(BM_FrameWithOrientations);

}  // namespace

BENCHMARK_MAIN();
