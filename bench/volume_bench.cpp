// Volume generation speed, in voxels per second on one thread (items_per_second).
//
//   ./dev bench --benchmark_filter=Volume
//
// BM_WhiteNoiseGray256 is the default object (256^3 white noise N(128, 32^2), 8-bit); the
// Mersenne Twister with std::normal_distribution is the baseline the paper's generator stands
// for; the reference path evaluates Phi^-1 for every voxel.
#include <benchmark/benchmark.h>

#include <random>

#include "stereobs/core/parallel.h"
#include "stereobs/core/portable_math.h"
#include "stereobs/core/random.h"
#include "stereobs/object/object_config.h"
#include "stereobs/study/study_config.h"

namespace {

using namespace stereobs;

object::ObjectModel DefaultModel(std::vector<std::string> sets = {}) {
  const Config config = study::LoadConfig(std::nullopt, sets);
  return object::CreateObjectModel(config, study::ReadRandomness(config));
}

// One 256^3 white-noise volume per iteration, on `threads` threads, by the default (fast) path
// or the reference path.
void WhiteNoiseGray256(benchmark::State& state, int threads, bool reference) {
  ThreadLimit limit(threads);
  const object::ObjectModel model = DefaultModel({"signal.type=none"});
  uint32_t index = 0;
  for (auto _ : state) {
    const object::ImageKey key{object::Hypothesis::kAbsent, index++};
    object::Volume v = reference ? model.GenerateReference(key) : model.Generate(key);
    benchmark::DoNotOptimize(std::get<Grid3<uint8_t>>(v).data());
  }
  state.SetItemsProcessed(state.iterations() * model.extent().Count());
}

void BM_WhiteNoiseGray256(benchmark::State& state) { WhiteNoiseGray256(state, 1, false); }
BENCHMARK(BM_WhiteNoiseGray256)->Unit(benchmark::kMillisecond);

void BM_WhiteNoiseGray256Reference(benchmark::State& state) { WhiteNoiseGray256(state, 1, true); }
BENCHMARK(BM_WhiteNoiseGray256Reference)->Unit(benchmark::kMillisecond);

void BM_WhiteNoiseGray256TwoThreads(benchmark::State& state) { WhiteNoiseGray256(state, 2, false); }
BENCHMARK(BM_WhiteNoiseGray256TwoThreads)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Mt19937NormalDistribution256(benchmark::State& state) {
  const int64_t n = int64_t{256} * 256 * 256;
  std::vector<uint8_t> out(static_cast<size_t>(n));
  uint32_t index = 0;
  for (auto _ : state) {
    std::mt19937 rng(index++);
    std::normal_distribution<double> normal(128.0, 32.0);
    for (auto& v : out) v = object::QuantizeGray(normal(rng));
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_Mt19937NormalDistribution256)->Unit(benchmark::kMillisecond);

// The imaging noise's normal quantiles: 2^16 uniforms from Philox words, one at a time
// (NormalQuantile) and in SIMD lanes (NormalQuantiles, the same bits); items are quantiles.
std::vector<double> NoiseUniforms() {
  const RandomStream stream{1, Stream::kImagingNoise, 0, 0};
  std::vector<uint32_t> words(4 * 32768);
  stream.Words(0, 32768, words.data());
  std::vector<double> p;
  for (size_t i = 0; i < words.size(); i += 2)
    p.push_back(UniformFromWords(words[i], words[i + 1]));
  return p;
}

void BM_NormalQuantileScalar(benchmark::State& state) {
  const std::vector<double> p = NoiseUniforms();
  std::vector<double> z(p.size());
  for (auto _ : state) {
    for (size_t i = 0; i < p.size(); ++i) z[i] = NormalQuantile(p[i]);
    benchmark::DoNotOptimize(z.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(p.size()));
}
BENCHMARK(BM_NormalQuantileScalar);

void BM_NormalQuantiles(benchmark::State& state) {
  const std::vector<double> p = NoiseUniforms();
  std::vector<double> z(p.size());
  const auto n = static_cast<size_t>(state.range(0));
  for (auto _ : state) {
    for (size_t i = 0; i < p.size(); i += n) NormalQuantiles(p.data() + i, n, z.data() + i);
    benchmark::DoNotOptimize(z.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(p.size()));
}
BENCHMARK(BM_NormalQuantiles)->Arg(64)->Arg(1024);

}  // namespace

BENCHMARK_MAIN();
