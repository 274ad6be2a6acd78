#include "stereobs/study/study_config.h"

#include "stereobs/display/display_config.h"
#include "stereobs/object/object_config.h"
#include "stereobs/observer/observer_config.h"
#include "stereobs/render/render_config.h"
#include "stereobs/study/comparisons.h"
#include "stereobs/study/estimation.h"
#include "stereobs/study/search.h"

namespace stereobs::study {

const Schema& StudySchema() {
  static const Schema schema = [] {
    Schema s;
    s.Int("study.seed", 1, "Seed of every random stream; same seed, same bytes out").AtLeast(0);
    s.String("study.rng", "philox",
             "Random engine: counter-based Philox, or the paper's Mersenne Twister (sequential, "
             "for comparison only)")
        .OneOf({"philox", "mt19937"});
    s.Int("study.images_per_class", 3500,
          "Images of each class (signal present, absent); the paper used 3500 (7000 in all)")
        .AtLeast(2)
        .AtMost(100000000);
    s.Bool("study.region_only", true,
           "Generate only the voxels the observers' rays can read (the same results, faster); "
           "false generates every image's whole volume");
    s.Bool("study.full_frames", false,
           "Render every image's whole frame in both eyes from its whole volume, as a reader "
           "would see it, instead of the pixels the observers read (the same results, slower)");
    object::AddObjectKeys(s);
    render::AddRenderKeys(s);
    display::AddDisplayKeys(s);
    observer::AddObserverKeys(s);
    AddCompareKeys(s);
    AddEstimationKeys(s);
    AddSearchKeys(s);
    return s;
  }();
  return schema;
}

object::Randomness ReadRandomness(const Config& c) {
  return {static_cast<uint64_t>(c.GetInt("study.seed")), c.GetString("study.rng") == "mt19937"
                                                             ? object::RandomEngine::kMt19937
                                                             : object::RandomEngine::kPhilox};
}

Config LoadConfig(const std::optional<std::string>& path, const std::vector<std::string>& sets) {
  Config config(StudySchema());
  if (path) config.MergeFile(*path);
  for (const std::string& s : sets) config.Set(s);
  return config;
}

}  // namespace stereobs::study
