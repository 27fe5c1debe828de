// C3D read throughput (MB/s of point data) from page cache: the largest shared file, a DEC
// integer file (the non-memcpy decode path) and a generated 100k-frame x 40-point trial.
//   cmake --preset release && cmake --build build/release --target bench_c3d
//   ./build/release/tests/bench/bench_c3d
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <benchmark/benchmark.h>

#include "protocol/c3d_file.hpp"

namespace {

std::filesystem::path data_dir() {
  if (const char* env = std::getenv("LEGIK_TEST_DATA"); env != nullptr && *env != '\0') return env;
  return std::filesystem::path(LEGIK_SOURCE_DIR) / ".." / "shared" / "data";
}

std::size_t point_bytes(const legik::C3dFile& f) {
  const std::size_t word = f.storage == legik::C3dStorage::Float ? 4 : 2;
  return f.frame_count * f.point_count * 4 * word;
}

void read_file(benchmark::State& state, const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) {
    state.SkipWithError(("missing " + path.string()).c_str());
    return;
  }
  std::size_t bytes = 0;
  for (auto _ : state) {
    const legik::C3dFile f = legik::read_c3d(path);
    bytes = point_bytes(f);
    benchmark::DoNotOptimize(f.points.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes * state.iterations()));
  state.counters["file_MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  state.counters["point_MB"] = static_cast<double>(bytes) / 1e6;
}

//! The largest shared C3D file (by size), found at run time.
std::filesystem::path largest_shared() {
  std::filesystem::path best;
  std::uintmax_t size = 0;
  std::error_code ec;
  for (const auto& e : std::filesystem::recursive_directory_iterator(data_dir() / "c3d", ec)) {
    if (e.is_regular_file() && e.path().extension() == ".c3d" && e.file_size() > size) {
      size = e.file_size();
      best = e.path();
    }
  }
  return best;
}

std::filesystem::path generated_large() {
  const auto path = std::filesystem::temp_directory_path() / "legik_bench_100k_x_40.c3d";
  if (std::filesystem::exists(path)) return path;
  legik::Trial t;
  t.rate = 100.0;
  t.frame_count = 100'000;
  t.units = "mm";
  for (int p = 0; p < 40; ++p) t.labels.push_back("M" + std::to_string(p));
  t.markers.resize(t.frame_count * t.labels.size());
  for (std::size_t i = 0; i < t.markers.size(); ++i) {
    const double v = static_cast<double>(i % 1000) * 1e-3;
    t.markers[i] = {v, 1.0 - v, 0.5 * v};
  }
  legik::write_c3d(legik::c3d_from_trial(t), path);
  return path;
}

void BM_ReadLargestSharedFile(benchmark::State& state) { read_file(state, largest_shared()); }
void BM_ReadDecIntegerFile(benchmark::State& state) {
  read_file(state, data_dir() / "c3d" / "c3dorg" / "sample04" / "sub_labels.c3d");
}
void BM_ReadPointHeavySharedFile(benchmark::State& state) {
  read_file(state, data_dir() / "c3d" / "pycgm" / "Movement_trial.c3d");
}
void BM_ReadGenerated100kFrames40Points(benchmark::State& state) {
  read_file(state, generated_large());
}

BENCHMARK(BM_ReadLargestSharedFile)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadDecIntegerFile)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadPointHeavySharedFile)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadGenerated100kFrames40Points)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
