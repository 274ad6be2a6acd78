// Ray casting speed on the default scene: 256^3 white noise, 256 x 256 per eye, step 0.25,
// front-to-back with early termination at 1e-6. items_per_second is trilinear samples per
// second (the figure that matters); each iteration renders one stereo pair. The label names the
// SIMD target the packets ran on, or "scalar" for the reference loop.
//
//   ./dev bench --benchmark_filter=Render
#include <benchmark/benchmark.h>

#include "stereobs/core/parallel.h"
#include "stereobs/object/object_config.h"
#include "stereobs/render/packet_caster.h"
#include "stereobs/render/render_config.h"
#include "stereobs/study/study_config.h"

namespace {

using namespace stereobs;

void RenderDefaultStereoPair(benchmark::State& state, int threads, bool simd = true,
                             bool prepared = false, const char* termination = "1e-6") {
  ThreadLimit limit(threads);
  const Config config =
      study::LoadConfig(std::nullopt, {std::string("render.simd=") + (simd ? "true" : "false"),
                                       std::string("render.termination=") + termination});
  const object::ObjectModel model =
      object::CreateObjectModel(config, study::ReadRandomness(config));
  const render::RenderSetup setup = render::CreateRenderSetup(config, model.extent());
  const object::Volume volume = model.Generate({object::Hypothesis::kPresent, 0});
  const render::PaddedVolume padded = render::Pad(volume, simd);
  const render::PixelWindow frame{0, 0, setup.rig.params().width, setup.rig.params().height};
  int64_t samples = 0;
  for (auto _ : state) {
    render::RenderCounters counters;
    render::StereoPair pair = prepared
                                  ? setup.caster.RenderStereo(padded, setup.rig, frame, &counters)
                                  : setup.caster.RenderStereo(volume, setup.rig, &counters);
    benchmark::DoNotOptimize(pair.left.data());
    samples += counters.samples;
  }
  state.SetItemsProcessed(samples);
  state.SetLabel(simd ? render::PacketTarget() : "scalar");
  state.counters["pairs_per_second"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_RenderDefaultStereoPair(benchmark::State& state) { RenderDefaultStereoPair(state, 1); }
BENCHMARK(BM_RenderDefaultStereoPair)->Unit(benchmark::kMillisecond);

// The scalar reference loop, for the speedup of the packets.
void BM_RenderDefaultStereoPairScalar(benchmark::State& state) {
  RenderDefaultStereoPair(state, 1, false);
}
BENCHMARK(BM_RenderDefaultStereoPairScalar)->Unit(benchmark::kMillisecond);

void BM_RenderDefaultStereoPairTwoThreads(benchmark::State& state) {
  RenderDefaultStereoPair(state, 2);
}
BENCHMARK(BM_RenderDefaultStereoPairTwoThreads)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same from a volume padded (and laid out for the packets) once, as for several views.
void BM_RenderPreparedStereoPair(benchmark::State& state) {
  RenderDefaultStereoPair(state, 1, true, true);
}
BENCHMARK(BM_RenderPreparedStereoPair)->Unit(benchmark::kMillisecond);

void BM_RenderPreparedStereoPairScalar(benchmark::State& state) {
  RenderDefaultStereoPair(state, 1, false, true);
}
BENCHMARK(BM_RenderPreparedStereoPairScalar)->Unit(benchmark::kMillisecond);

void BM_RenderPreparedStereoPairTwoThreads(benchmark::State& state) {
  RenderDefaultStereoPair(state, 2, true, true);
}
BENCHMARK(BM_RenderPreparedStereoPairTwoThreads)->Unit(benchmark::kMillisecond)->UseRealTime();

// Rays stopped where VTK's fixed-point caster stops them (less than 255/32767 of the light
// left): about 40 % of the default's samples, for the comparison in bench/vtk_compare.cpp.
void BM_RenderPreparedStereoPairVtkTermination(benchmark::State& state) {
  RenderDefaultStereoPair(state, 1, true, true, "0.0077822");
}
BENCHMARK(BM_RenderPreparedStereoPairVtkTermination)->Unit(benchmark::kMillisecond);

void BM_RenderPreparedStereoPairVtkTerminationTwoThreads(benchmark::State& state) {
  RenderDefaultStereoPair(state, 2, true, true, "0.0077822");
}
BENCHMARK(BM_RenderPreparedStereoPairVtkTerminationTwoThreads)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
