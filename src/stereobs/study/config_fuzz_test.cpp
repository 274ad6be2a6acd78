// A deterministic configuration fuzzer: a few hundred mutations of a small study (values of
// every type and range for every key, sweeps, damaged TOML text). Each must load and run to a
// result with finite numbers, or stop with a clean Error: never an internal error, another
// exception, a crash (the sanitizer build runs this too) or a hang.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <future>
#include <random>
#include <stdexcept>
#include <thread>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/display/display_config.h"
#include "stereobs/object/object_config.h"
#include "stereobs/render/render_config.h"
#include "stereobs/study/estimation.h"
#include "stereobs/study/pipeline.h"
#include "stereobs/study/results.h"
#include "stereobs/study/run.h"
#include "stereobs/study/study_config.h"

namespace stereobs::study {
namespace {

const char* kBase = R"(
[volume]
size = 24
[signal]
depth = 5.0
size = 2.0
[camera]
width = 32
height = 32
fov_y = 30.0
focal_distance = 72.0
eye_separation = 8.0
[observer]
roi_size = 4
volume_roi_size = 2
lg_width = 3.0
channel_count = 3
[study]
images_per_class = 100
)";

const char* kValues[] = {
    "0",
    "1",
    "-1",
    "2",
    "3",
    "8",
    "0.5",
    "-0.5",
    "1e-300",
    "-1e-300",
    "1e308",
    "-1e308",
    "1e-320",
    "9223372036854775807",
    "-9223372036854775808",
    "9007199254740993",
    "nan",
    "inf",
    "-inf",
    "true",
    "false",
    "\"\"",
    "\"white\"",
    "\"lumpy\"",
    "\"clustered_lumpy\"",
    "\"file\"",
    "\"none\"",
    "\"gsdf\"",
    "\"passive\"",
    "\"xray\"",
    "\"mip\"",
    "\"nearest\"",
    "\"table\"",
    "\"parallel_trim\"",
    "\"gabor\"",
    "\"dog\"",
    "\"mt19937\"",
    "\"float32\"",
    "\"/no/such/file.nii\"",
    "\"/dev/null\"",
    "\"/tmp\"",
    "[]",
    "[0]",
    "[1, 2]",
    "[1, 2, 3]",
    "[0.0, 0.0, 0.0]",
    "[-1, 2, 3]",
    "[\"hotelling:stereo\"]",
    "[\"cho:left\", \"cho:left\"]",
    "[\"hotelling:volume\", \"cho:stereo\"]",
    "{a = 1}",
    "\"\\u0000\"",
    "1979-05-27",
    "0x10",
    "1_000",
};

// The keys the mutations touch: all of them, and a few more often than chance would.
std::vector<std::string> Keys() {
  std::vector<std::string> keys;
  for (const KeySpec& spec : StudySchema().keys()) keys.push_back(spec.key);
  return keys;
}

// A mutated study: its TOML text and the --set overrides applied after it.
struct Mutation {
  std::string text = kBase;
  std::vector<std::string> sets;
};

// A value the key might plausibly hold: its bounds, its default scaled, one of its choices.
std::string Plausible(std::mt19937& rng, const KeySpec& spec) {
  auto pick = [&](size_t n) { return static_cast<size_t>(rng() % n); };
  if (!spec.choices.empty()) {
    const std::string& c = spec.choices[pick(spec.choices.size())];
    return spec.type == ValueType::kStringList ? "[\"" + c + "\"]" : "\"" + c + "\"";
  }
  if (spec.type == ValueType::kBool) return pick(2) ? "true" : "false";
  if (spec.type != ValueType::kInt && spec.type != ValueType::kFloat) return "[]";
  double def = spec.type == ValueType::kInt
                   ? static_cast<double>(std::get<int64_t>(spec.default_value))
                   : std::get<double>(spec.default_value);
  const double candidates[] = {
      spec.min.value_or(-1e9), spec.max.value_or(1e9), def * 2, def / 2, def + 1, def - 1, 0.0};
  const double v = candidates[pick(std::size(candidates))];
  if (spec.type == ValueType::kInt) return std::to_string(static_cast<int64_t>(v));
  return FormatConfigValue(v);
}

Mutation Mutate(std::mt19937& rng, const std::vector<std::string>& keys) {
  Mutation m;
  auto pick = [&](size_t n) { return static_cast<size_t>(rng() % n); };
  // Float voxels keep what 8-bit ones would clip: a quarter of the cases start from them.
  if (pick(4) == 0) m.sets.push_back("volume.voxel_type=\"float32\"");
  const int edits = 1 + static_cast<int>(pick(2));
  for (int e = 0; e < edits; ++e) {
    const std::string& key = keys[pick(keys.size())];
    const std::string value =
        pick(2) ? kValues[pick(std::size(kValues))] : Plausible(rng, *StudySchema().Find(key));
    switch (pick(10)) {
      case 0:  // a sweep over the key
        m.text += "\n[sweep]\n\"" + key + "\" = [" + (pick(2) ? "0, 1" : value) + "]\n";
        break;
      case 1:  // damage the text: a byte flipped, or the file cut short
        if (pick(2))
          m.text[pick(m.text.size())] = static_cast<char>(rng());
        else
          m.text.resize(pick(m.text.size()));
        break;
      case 2:  // a value in the file, in the key's table
        m.text += "\n[" + key.substr(0, key.rfind('.')) + "]\n" + key.substr(key.rfind('.') + 1) +
                  " = " + value + "\n";
        break;
      default:  // an override, as --set gives it
        m.sets.push_back(key + "=" + value);
        break;
    }
  }
  return m;
}

// Small enough to run in a test: the images, pixels, samples and the blur's taps are bounded.
// A blur of sigma 8 already reaches beyond every axis (radius 32); one of 100 runs the same
// loop with 12 times its taps, most of a case's time.
bool SmallEnough(const Config& c) {
  return c.GetInt("volume.size") <= 32 && c.GetFloat("imaging.blur_sigma") <= 8 &&
         c.GetInt("camera.width") <= 48 && c.GetInt("camera.height") <= 48 &&
         c.GetInt("study.images_per_class") <= 200 && c.GetFloat("render.step") >= 0.1 &&
         c.GetInt("observer.roi_size") <= 4 && c.GetInt("observer.volume_roi_size") <= 3 &&
         c.SweepPoints().size() <= 3 && c.GetString("background.type") == "white";
}

enum class Outcome { kError, kRan, kTooLarge };

Outcome Try(const Mutation& m) {
  Config config(StudySchema());
  try {
    config.MergeString(m.text, "fuzz.toml");
    for (const std::string& set : m.sets) config.Set(set);
    CheckConfig(config);
    // What `stereobs config` accepts, `run` accepts at its checks: only the memory, which
    // depends on the machine, may still refuse it.
    try {
      if (IsEstimation(config)) {
        for (const SweepPoint& point : config.SweepPoints()) CheckEstimation(config.AtPoint(point));
      } else {
        CheckStudy(config, 1);
      }
    } catch (const Error& e) {
      if (std::string(e.what()).find(" of memory, but only ") == std::string::npos)
        throw std::logic_error(std::string("stereobs config accepts what run refuses: ") +
                               e.what());
      return Outcome::kTooLarge;
    }
    if (!SmallEnough(config)) return Outcome::kTooLarge;
    // What `stereobs volume` and `stereobs render` write, checked first (a study that then
    // fails cleanly must not hide them): one whole volume, its stereo pair and the pair as
    // displayed, every value finite, or the configuration refused.
    const Config first = config.AtPoint(config.SweepPoints().front());
    const object::Randomness randomness = ReadRandomness(first);
    const object::ObjectModel model = object::CreateObjectModel(first, randomness);
    const object::ImageKey key{object::Hypothesis::kPresent, 0};
    const object::Volume volume = model.Generate(key);
    const object::VolumeStats stats = object::ComputeStats(volume);
    if (!std::isfinite(stats.mean) || !std::isfinite(stats.variance))
      throw std::runtime_error("the volume holds values that are not finite numbers");
    const render::RenderSetup setup = render::CreateRenderSetup(first, model.extent());
    const display::DisplayModel display = display::CreateDisplayModel(first, randomness.seed);
    const render::StereoPair pair =
        display.Apply(setup.caster.RenderStereo(volume, setup.rig), key);
    for (const Image<float>* image : {&pair.left, &pair.right})
      for (int64_t n = 0; n < image->size(); ++n)
        if (!std::isfinite(image->data()[n]))
          throw std::runtime_error("a displayed pixel is " + std::to_string(image->data()[n]));
    for (const SweepPoint& point : config.SweepPoints()) {
      const StudyPipeline pipeline(config.AtPoint(point));
      const StudyResult result = pipeline.Run();
      EXPECT_TRUE(result.complete);
      CheckFinite(result);
    }
    return Outcome::kRan;
  } catch (const Error& e) {
    if (std::getenv("STEREOBS_FUZZ_VERBOSE")) std::printf("error: %s\n", e.what());
    return Outcome::kError;
  }
}

TEST(ConfigFuzz, the_unmutated_study_runs) { EXPECT_EQ(Try(Mutation{}), Outcome::kRan); }

TEST(ConfigFuzz, every_mutation_is_a_clean_error_or_a_finite_result) {
  std::mt19937 rng(20261214);
  const std::vector<std::string> keys = Keys();
  int errors = 0, ran = 0, large = 0;
  constexpr int kCases = 1500;
  for (int n = 0; n < kCases; ++n) {
    const Mutation m = Mutate(rng, keys);
    std::string text = m.text;
    for (const std::string& set : m.sets) text += "--set " + set + "\n";
    // Each case in its own thread with a deadline: a hang fails the test instead of the suite.
    auto future = std::async(std::launch::async, [&] { return Try(m); });
    if (future.wait_for(std::chrono::seconds(60)) != std::future_status::ready) {
      ADD_FAILURE() << "case " << n << " did not finish in 60 s:\n" << text;
      std::_Exit(1);  // the thread cannot be cancelled
    }
    try {
      switch (future.get()) {
        case Outcome::kError:
          ++errors;
          break;
        case Outcome::kRan:
          ++ran;
          break;
        case Outcome::kTooLarge:
          ++large;
          break;
      }
    } catch (const InternalError& e) {
      ADD_FAILURE() << "case " << n << ": internal error " << e.what() << "\n" << text;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "case " << n << ": " << typeid(e).name() << ": " << e.what() << "\n" << text;
    }
  }
  std::printf("%d cases: %d clean errors, %d ran, %d valid but too large to run here\n", kCases,
              errors, ran, large);
  // The corpus exercises both sides: a fuzzer whose every case is rejected tests nothing.
  EXPECT_GT(errors, kCases / 10);
  EXPECT_GT(ran, kCases / 10);
}

}  // namespace
}  // namespace stereobs::study
