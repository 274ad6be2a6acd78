#include "stereobs/study/study_config.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "stereobs/core/test_support.h"
#include "stereobs/study/results.h"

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

std::string Write(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path.string();
}

TEST(StudyConfig, sweeps_from_a_file_make_every_combination) {
  const Config c = LoadConfig(Write("stereobs_sweep.toml",
                                    "[sweep]\n\"display.crosstalk\" = [0, 0.05, 0.1]\n"
                                    "camera.eye_separation = {from = 40, to = 80, steps = 3}\n"),
                              {});
  // A TOML table has no order: a file's sweeps come sorted by key.
  ASSERT_EQ(c.sweeps().size(), 2u);
  EXPECT_EQ(c.sweeps()[0].key, "camera.eye_separation");
  EXPECT_EQ(c.sweeps()[0].values, (std::vector<double>{40, 60, 80}));
  const std::vector<SweepPoint> points = c.SweepPoints();
  ASSERT_EQ(points.size(), 9u);
  EXPECT_EQ(points[4], (SweepPoint{{"camera.eye_separation", 60}, {"display.crosstalk", 0.05}}));
  const Config at = c.AtPoint(points[8]);
  EXPECT_EQ(at.GetFloat("display.crosstalk"), 0.1);
  EXPECT_EQ(at.GetFloat("camera.eye_separation"), 80);
  EXPECT_TRUE(at.sweeps().empty());
  EXPECT_NE(at.OriginOf("display.crosstalk").ToString().find("stereobs_sweep.toml:2"),
            std::string::npos);
}

TEST(StudyConfig, a_plain_study_is_one_point_and_sweeps_print_back) {
  EXPECT_EQ(LoadConfig(std::nullopt, {}).SweepPoints().size(), 1u);
  const Config c = LoadConfig(std::nullopt, {"sweep.study.images_per_class=[100, 200]"});
  const Config back = LoadConfig(Write("stereobs_sweep_back.toml", c.ToToml()), {});
  ASSERT_EQ(back.sweeps().size(), 1u);
  EXPECT_EQ(back.sweeps()[0].key, "study.images_per_class");
  EXPECT_EQ(back.SweepPoints()[1][0].second, 200);
  EXPECT_EQ(back.AtPoint(back.SweepPoints()[1]).GetInt("study.images_per_class"), 200);
}

TEST(StudyConfig, sweep_labels_print_integer_keys_as_integers) {
  EXPECT_EQ(PointLabel({{"study.seed", 1.0}, {"display.crosstalk", 0.0}}),
            "study.seed = 1, display.crosstalk = 0.0");
  EXPECT_EQ(PointLabel({{"volume.size", 64.0}, {"signal.depth", 12.5}}),
            "volume.size = 64, signal.depth = 12.5");
}

TEST(StudyConfig, bad_sweeps_are_errors) {
  using stereobs::testing::ErrorOf;
  EXPECT_NE(ErrorOf([] {
              LoadConfig(std::nullopt, {"sweep.camera.method=[1]"});
            }).find("only numeric fields can be swept"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              LoadConfig(std::nullopt, {"sweep.volume.size=[32, 40.5]"});
            }).find("must be an integer"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              LoadConfig(
                  Write("stereobs_bad_sweep.toml", "[sweep]\n\"display.crosstalk\" = \"x\"\n"), {});
            }).find("stereobs_bad_sweep.toml:2"),
            std::string::npos);
}

TEST(StudyConfig, every_key_is_documented) {
  for (const KeySpec& spec : StudySchema().keys()) EXPECT_FALSE(spec.doc.empty()) << spec.key;
}

}  // namespace
}  // namespace stereobs::study
