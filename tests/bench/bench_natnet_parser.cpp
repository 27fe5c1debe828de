// NatNet frame parsing cost: the captured Motive 2.1 frame (6 labeled markers, NatNet 3.0) and
// synthetic 200-labeled-marker frames (3.0 and 4.1), parsed into one reused Frame.
#include <benchmark/benchmark.h>

#include <cstdlib>

#include "protocol/natnet_encoder.hpp"
#include "protocol/natnet_parser.hpp"
#include "tests/support/byte_files.hpp"

namespace {

namespace nn = legik::natnet;

std::vector<std::byte> captured_frame() {
  const char* env = std::getenv("LEGIK_TEST_DATA");
  const std::string root = env != nullptr ? env : LEGIK_BENCH_DATA_DIR;
  return legik::test::read_bytes(root + "/natnet/python_natnet/mocapframe_packet_v3.bin");
}

std::vector<std::byte> synthetic_frame(std::size_t labeled, nn::NatNetVersion v) {
  nn::Frame f;
  f.frame_number = 1;
  f.marker_sets = {{"all", std::vector<nn::Vec3f>(labeled)}};
  f.labeled_markers.resize(labeled);
  f.rigid_bodies.resize(2);
  std::vector<std::byte> bytes;
  if (nn::encode_frame(f, v, bytes)) std::abort();
  return bytes;
}

void parse_loop(benchmark::State& state, const std::vector<std::byte>& bytes, nn::NatNetVersion v) {
  nn::Frame frame;
  for (auto _ : state) {
    const nn::ParseResult r = nn::parse_frame(bytes, v, frame);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(frame.frame_number);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
}

void BM_ParseCapturedFrame30_6Labeled(benchmark::State& state) {
  parse_loop(state, captured_frame(), {3, 0});
}
void BM_ParseFrame30_200Labeled(benchmark::State& state) {
  parse_loop(state, synthetic_frame(200, {3, 0}), {3, 0});
}
void BM_ParseFrame41_200Labeled(benchmark::State& state) {
  parse_loop(state, synthetic_frame(200, {4, 1}), {4, 1});
}
void BM_EncodeFrame30_200Labeled(benchmark::State& state) {
  nn::Frame f;
  if (!nn::parse_frame(synthetic_frame(200, {3, 0}), {3, 0}, f).ok()) std::abort();
  std::vector<std::byte> out;
  for (auto _ : state) {
    benchmark::DoNotOptimize(nn::encode_frame(f, {3, 0}, out));
  }
}

BENCHMARK(BM_ParseCapturedFrame30_6Labeled);
BENCHMARK(BM_ParseFrame30_200Labeled);
BENCHMARK(BM_ParseFrame41_200Labeled);
BENCHMARK(BM_EncodeFrame30_200Labeled);

}  // namespace

BENCHMARK_MAIN();
