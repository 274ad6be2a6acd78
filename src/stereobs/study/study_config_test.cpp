#include "stereobs/study/study_config.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace stereobs::study {
namespace {

TEST(StudyConfig, defaults_are_the_papers_settings) {
  const Config c = LoadConfig(std::nullopt, {});
  EXPECT_EQ(c.GetInt("volume.size"), 256);
  EXPECT_EQ(c.GetString("background.type"), "white");
  EXPECT_EQ(c.GetFloat("background.white.mean"), 128.0);
  EXPECT_EQ(c.GetFloat("background.white.stddev"), 32.0);
  EXPECT_EQ(c.GetString("volume.voxel_type"), "uint8");
  EXPECT_EQ(c.GetFloat("imaging.blur_sigma"), 0.0);
}

TEST(StudyConfig, printed_defaults_parse_back_to_the_defaults) {
  const Config defaults = LoadConfig(std::nullopt, {});
  const auto path = std::filesystem::temp_directory_path() / "stereobs_defaults.toml";
  std::ofstream(path) << defaults.ToToml();
  const Config back = LoadConfig(path.string(), {});
  for (const KeySpec& spec : StudySchema().keys())
    EXPECT_EQ(back.Get(spec.key), defaults.Get(spec.key)) << spec.key;
}

TEST(StudyConfig, set_applies_after_the_file_in_order) {
  const auto path = std::filesystem::temp_directory_path() / "stereobs_order.toml";
  std::ofstream(path) << "[volume]\nsize = 64\n";
  const Config c = LoadConfig(path.string(), {"volume.size=32", "volume.size=48"});
  EXPECT_EQ(c.GetInt("volume.size"), 48);
}

TEST(StudyConfig, every_key_is_documented) {
  for (const KeySpec& spec : StudySchema().keys()) EXPECT_FALSE(spec.doc.empty()) << spec.key;
}

}  // namespace
}  // namespace stereobs::study
