// TRC parse throughput (shared files, from memory) and synthetic-trial generation speed.
// Run: build/release/tests/bench/bench_trc_synth [--benchmark_repetitions=5]
// Data: $LEGIK_TEST_DATA or <source>/../shared/data.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "protocol/trc_reader.hpp"
#include "solver/synthetic_trial.hpp"

namespace {

std::filesystem::path data_dir() {
  if (const char* env = std::getenv("LEGIK_TEST_DATA"); env != nullptr && *env != '\0') return env;
  return std::filesystem::path(LEGIK_SOURCE_DIR) / ".." / "shared" / "data";
}

void BM_ParseTrc(benchmark::State& state, const char* file) {
  std::ifstream in(data_dir() / "trc" / file, std::ios::binary);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (text.empty()) {
    state.SkipWithError("shared TRC file not found (set LEGIK_TEST_DATA)");
    return;
  }
  for (auto _ : state) {
    auto trial = legik::parse_trc(text, file);
    benchmark::DoNotOptimize(trial.markers.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(text.size()));
}
BENCHMARK_CAPTURE(BM_ParseTrc, gait, "btk/Gait.trc")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ParseTrc, static, "osim/subject01_static.trc")->Unit(benchmark::kMillisecond);

void BM_MakeSyntheticTrial(benchmark::State& state) {
  legik::SynthOptions o;
  o.seconds = 20.0;
  o.rate = 100.0;
  o.noise_mm = 1.0;
  o.marker_set = static_cast<legik::MarkerSet>(state.range(0));
  for (auto _ : state) {
    auto trial = legik::make_synthetic_trial(o);
    benchmark::DoNotOptimize(trial.markers.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * 2000);  // frames
}
BENCHMARK(BM_MakeSyntheticTrial)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
