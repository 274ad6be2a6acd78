#include "stereobs/study/study_config.h"

#include "stereobs/display/display_config.h"
#include "stereobs/object/object_config.h"
#include "stereobs/render/render_config.h"

namespace stereobs::study {

const Schema& StudySchema() {
  static const Schema schema = [] {
    Schema s;
    s.Int("study.seed", 1, "Seed of every random stream; same seed, same bytes out").AtLeast(0);
    s.String("study.rng", "philox",
             "Random engine: counter-based Philox, or the paper's Mersenne Twister (sequential, "
             "for comparison only)")
        .OneOf({"philox", "mt19937"});
    object::AddObjectKeys(s);
    render::AddRenderKeys(s);
    display::AddDisplayKeys(s);
    return s;
  }();
  return schema;
}

Config LoadConfig(const std::optional<std::string>& path, const std::vector<std::string>& sets) {
  Config config(StudySchema());
  if (path) config.MergeFile(*path);
  for (const std::string& s : sets) config.Set(s);
  return config;
}

}  // namespace stereobs::study
