// The paired comparisons a study computes after each point (study/comparisons.h), at the
// default study's size: 1750 test images per class. The study draws its resamples once and
// evaluates each observer's SNR on them once per point; every difference, ratio and
// efficiency is then arithmetic on those values.
#include <benchmark/benchmark.h>

#include <vector>

#include "stereobs/core/parallel.h"
#include "stereobs/core/random.h"
#include "stereobs/stats/comparison.h"

namespace {

using stereobs::RandomStream;
using stereobs::Stream;

struct Statistics {
  std::vector<double> a1, a0, b1, b0;
};

Statistics Make(int n) {
  Statistics s;
  const RandomStream r{3, Stream::kBootstrap, 9, 0};
  for (int i = 0; i < n; ++i) {
    const double shared = r.NormalAt(static_cast<uint64_t>(2 * i));
    const double own = r.NormalAt(static_cast<uint64_t>(2 * i + 1));
    (i % 2 ? s.a1 : s.a0).push_back(shared + (i % 2 ? 1.2 : 0.0));
    (i % 2 ? s.b1 : s.b0).push_back(0.9 * shared + 0.4 * own + (i % 2 ? 1.0 : 0.0));
  }
  return s;
}

void BM_AucDifferencePaired(benchmark::State& state) {
  const Statistics s = Make(3500);
  for (auto _ : state)
    benchmark::DoNotOptimize(
        stereobs::stats::AucDifference({&s.a1, &s.a0}, {&s.b1, &s.b0}, true, 0.95));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_AucDifferencePaired)->Unit(benchmark::kMillisecond);

// What a study pays once: the resamples of its test images (compare.resamples' default, 2000).
void BM_DrawResamples(benchmark::State& state) {
  stereobs::ThreadLimit limit(static_cast<int>(state.range(0)));
  for (auto _ : state)
    benchmark::DoNotOptimize(stereobs::stats::DrawResamples(1750, 1750, 2000, 1));
  state.SetItemsProcessed(state.iterations() * 2000);  // resamples
}
BENCHMARK(BM_DrawResamples)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// What each observer of each point pays: its held-out SNR on every resample.
void BM_BootstrapSnr(benchmark::State& state) {
  const Statistics s = Make(3500);
  const stereobs::stats::Resamples r = stereobs::stats::DrawResamples(1750, 1750, 2000, 1);
  stereobs::ThreadLimit limit(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(stereobs::stats::BootstrapSnr({&s.a1, &s.a0}, r));
  state.SetItemsProcessed(state.iterations() * 2000);
}
BENCHMARK(BM_BootstrapSnr)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
