#include "stereobs/core/config.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "stereobs/core/test_support.h"

namespace stereobs {
namespace {

Schema TestSchema() {
  Schema s;
  s.Int("volume.size", 256, "Edge").AtLeast(1).AtMost(4096);
  s.String("background.type", "white", "Kind").OneOf({"white", "lumpy"});
  s.Float("background.white.mean", 128.0, "Mean");
  s.Float("background.white.stddev", 32.0, "Sd").AtLeast(0);
  s.Float("display.beta", 0.0, "Crosstalk").AtLeast(0).Below(1);
  s.Bool("render.early_termination", true, "Stop early");
  s.FloatList("signal.offset", {0.0, 0.0}, "Offset").Length(2);
  s.IntList("file.shape", {0, 0, 0}, "Shape").Length(3).AtLeast(0);
  s.String("file.path", "", "Path");
  return s;
}

using testing::ErrorOf;

std::string WriteTemp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path.string();
}

TEST(Config, every_key_starts_at_its_default) {
  const Schema schema = TestSchema();
  const Config c(schema);
  EXPECT_EQ(c.GetInt("volume.size"), 256);
  EXPECT_EQ(c.GetString("background.type"), "white");
  EXPECT_DOUBLE_EQ(c.GetFloat("background.white.stddev"), 32.0);
  EXPECT_TRUE(c.GetBool("render.early_termination"));
  EXPECT_TRUE(c.IsDefault("volume.size"));
}

TEST(Config, file_values_override_defaults_and_record_their_line) {
  const Schema schema = TestSchema();
  Config c(schema);
  c.MergeString("[volume]\nsize = 64\n\n[background.white]\nmean = 100\n", "study.toml");
  EXPECT_EQ(c.GetInt("volume.size"), 64);
  EXPECT_DOUBLE_EQ(c.GetFloat("background.white.mean"), 100.0);  // an integer is a number
  EXPECT_EQ(c.OriginOf("volume.size").ToString(), "study.toml:2");
  EXPECT_EQ(c.OriginOf("background.white.mean").ToString(), "study.toml:5");
  EXPECT_FALSE(c.IsDefault("volume.size"));
}

TEST(Config, relative_paths_in_a_file_resolve_against_its_directory) {
  Schema schema;
  schema.String("data.path", "", "A file").Path();
  schema.String("data.profile", "", "A name or a file").Path(KeySpec::PathKind::kPathOrName);
  schema.String("data.name", "", "Not a path");
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "stereobs_config_paths" / "sub";
  std::filesystem::create_directories(dir);
  const std::string file = (dir / "study.toml").string();
  std::ofstream(file) << "[data]\npath = \"../volumes/a.nii\"\nprofile = \"lab.toml\"\n"
                         "name = \"x/y\"\n";
  Config c(schema);
  c.MergeFile(file);
  EXPECT_EQ(c.GetString("data.path"), (dir.parent_path() / "volumes" / "a.nii").string());
  EXPECT_EQ(c.GetString("data.profile"), (dir / "lab.toml").string());
  EXPECT_EQ(c.GetString("data.name"), "x/y");  // not a path key: as written
  // Absolute paths, shipped names, --set values (the working directory's) and text that names
  // no file stay as given.
  std::ofstream(file) << "[data]\npath = \"/abs/a.nii\"\nprofile = \"passive_polarized\"\n";
  Config d(schema);
  d.MergeFile(file);
  EXPECT_EQ(d.GetString("data.path"), "/abs/a.nii");
  EXPECT_EQ(d.GetString("data.profile"), "passive_polarized");
  d.Set("data.path=rel/a.nii");
  EXPECT_EQ(d.GetString("data.path"), "rel/a.nii");
  Config e(schema);
  e.MergeString("data.path = \"rel/a.nii\"\n", "results.json");
  EXPECT_EQ(e.GetString("data.path"), "rel/a.nii");
  // Printed and read back from elsewhere, the configuration names the same file.
  Config back(schema);
  back.MergeFile(WriteTemp("stereobs_config_paths_back.toml", c.ToToml()));
  EXPECT_EQ(back.GetString("data.path"), c.GetString("data.path"));
}

TEST(Config, dotted_keys_and_tables_are_the_same_thing) {
  const Schema schema = TestSchema();
  Config c(schema);
  c.MergeString("volume.size = 32\nbackground.white.stddev = 0.5\n", "a.toml");
  EXPECT_EQ(c.GetInt("volume.size"), 32);
  EXPECT_DOUBLE_EQ(c.GetFloat("background.white.stddev"), 0.5);
}

TEST(Config, set_overrides_with_toml_values_and_bare_words) {
  const Schema schema = TestSchema();
  Config c(schema);
  c.Set("volume.size=64");
  c.Set("background.type=lumpy");
  c.Set("background.white.mean=1e2");
  c.Set("signal.offset=[1.5, -2]");
  c.Set("render.early_termination=false");
  c.Set("file.path=/tmp/a b.nii");
  EXPECT_EQ(c.GetInt("volume.size"), 64);
  EXPECT_EQ(c.GetString("background.type"), "lumpy");
  EXPECT_DOUBLE_EQ(c.GetFloat("background.white.mean"), 100.0);
  EXPECT_EQ(c.GetFloatList("signal.offset"), (std::vector<double>{1.5, -2.0}));
  EXPECT_FALSE(c.GetBool("render.early_termination"));
  EXPECT_EQ(c.GetString("file.path"), "/tmp/a b.nii");
  EXPECT_EQ(c.OriginOf("volume.size").ToString(), "--set volume.size=64");
}

TEST(Config, unknown_key_names_file_line_suggestion_and_valid_keys) {
  const Schema schema = TestSchema();
  Config c(schema);
  const std::string m = ErrorOf([&] { c.MergeString("[volume]\nsise = 64\n", "study.toml"); });
  EXPECT_NE(m.find("study.toml:2"), std::string::npos) << m;
  EXPECT_NE(m.find("unknown key 'volume.sise'"), std::string::npos) << m;
  EXPECT_NE(m.find("did you mean 'volume.size'"), std::string::npos) << m;
  EXPECT_NE(m.find("Keys in [volume]: size"), std::string::npos) << m;
}

TEST(Config, unknown_table_is_an_error) {
  const Schema schema = TestSchema();
  Config c(schema);
  const std::string m = ErrorOf([&] { c.MergeString("[volumes]\nsize = 1\n", "s.toml"); });
  EXPECT_NE(m.find("s.toml:1: unknown table [volumes]; did you mean [volume]?"), std::string::npos)
      << m;
  EXPECT_NE(m.find("Tables: background, display, file, render, signal, volume"), std::string::npos)
      << m;
}

TEST(Config, unknown_key_in_set_is_an_error) {
  const Schema schema = TestSchema();
  Config c(schema);
  const std::string m = ErrorOf([&] { c.Set("volume.sizes=3"); });
  EXPECT_NE(m.find("--set volume.sizes=3"), std::string::npos) << m;
  EXPECT_NE(m.find("did you mean 'volume.size'"), std::string::npos) << m;
}

TEST(Config, wrong_types_say_what_is_expected) {
  const Schema schema = TestSchema();
  Config c(schema);
  std::string m = ErrorOf([&] { c.MergeString("volume.size = \"big\"\n", "s.toml"); });
  EXPECT_NE(m.find("s.toml:1: volume.size must be an integer"), std::string::npos) << m;
  EXPECT_NE(m.find("the string \"big\""), std::string::npos) << m;
  m = ErrorOf([&] { c.MergeString("volume.size = 2.5\n", "s.toml"); });
  EXPECT_NE(m.find("must be an integer"), std::string::npos) << m;
  m = ErrorOf([&] { c.Set("volume.size=abc"); });
  EXPECT_NE(m.find("must be an integer"), std::string::npos) << m;
  m = ErrorOf([&] { c.MergeString("render.early_termination = 1\n", "s.toml"); });
  EXPECT_NE(m.find("must be a boolean"), std::string::npos) << m;
  m = ErrorOf([&] { c.MergeString("[volume.size]\nx = 1\n", "s.toml"); });
  EXPECT_NE(m.find("volume.size must be an integer"), std::string::npos) << m;
  m = ErrorOf([&] { c.MergeString("background = 3\n", "s.toml"); });
  EXPECT_NE(m.find("is a table of settings"), std::string::npos) << m;
}

TEST(Config, out_of_range_values_name_the_valid_range) {
  const Schema schema = TestSchema();
  Config c(schema);
  std::string m = ErrorOf([&] { c.Set("volume.size=-3"); });
  EXPECT_NE(m.find("volume.size must be an integer in [1, 4096], got -3"), std::string::npos) << m;
  m = ErrorOf([&] { c.Set("display.beta=1"); });
  EXPECT_NE(m.find("display.beta must be a number in [0, 1), got 1"), std::string::npos) << m;
  m = ErrorOf([&] { c.Set("background.white.stddev=-0.1"); });
  EXPECT_NE(m.find("at least 0"), std::string::npos) << m;
  m = ErrorOf([&] { c.Set("file.shape=[1, -2, 3]"); });
  EXPECT_NE(m.find("file.shape elements must be"), std::string::npos) << m;
}

TEST(Config, nan_and_infinity_are_rejected) {
  const Schema schema = TestSchema();
  Config c(schema);
  std::string m = ErrorOf([&] { c.Set("background.white.mean=nan"); });
  EXPECT_NE(m.find("must be a finite number"), std::string::npos) << m;
  m = ErrorOf([&] { c.MergeString("background.white.mean = -inf\n", "s.toml"); });
  EXPECT_NE(m.find("s.toml:1"), std::string::npos) << m;
  EXPECT_NE(m.find("must be a finite number"), std::string::npos) << m;
}

TEST(Config, strings_outside_their_choices_are_rejected) {
  const Schema schema = TestSchema();
  Config c(schema);
  const std::string m = ErrorOf([&] { c.Set("background.type=lumpi"); });
  EXPECT_NE(m.find("one of \"white\", \"lumpy\", got \"lumpi\""), std::string::npos) << m;
}

TEST(Config, lists_must_have_their_length) {
  const Schema schema = TestSchema();
  Config c(schema);
  const std::string m = ErrorOf([&] { c.Set("signal.offset=[1.0]"); });
  EXPECT_NE(m.find("of length 2, got 1 elements"), std::string::npos) << m;
}

TEST(Config, malformed_toml_names_the_line) {
  const Schema schema = TestSchema();
  Config c(schema);
  const std::string m =
      ErrorOf([&] { c.MergeString("[volume]\nsize = 64\nmean = = 3\n", "bad.toml"); });
  EXPECT_NE(m.find("bad.toml:3: invalid TOML"), std::string::npos) << m;
}

TEST(Config, missing_file_is_an_error) {
  const Schema schema = TestSchema();
  Config c(schema);
  const std::string m = ErrorOf([&] { c.MergeFile("/nonexistent/study.toml"); });
  EXPECT_NE(m.find("configuration file '/nonexistent/study.toml': no such file"), std::string::npos)
      << m;
}

TEST(Config, set_without_equals_sign_is_an_error) {
  const Schema schema = TestSchema();
  Config c(schema);
  EXPECT_NE(ErrorOf([&] { c.Set("volume.size"); }).find("expected key=value"), std::string::npos);
}

TEST(Config, fail_names_the_key_value_and_origin) {
  const Schema schema = TestSchema();
  Config c(schema);
  c.MergeString("\n[volume]\nsize = 8\n", "s.toml");
  const std::string m = ErrorOf([&] { c.Fail("volume.size", "too small for the signal"); });
  EXPECT_EQ(m, "s.toml:3: volume.size = 8: too small for the signal");
  const std::string d = ErrorOf([&] { c.Fail("background.type", "not here"); });
  EXPECT_EQ(d, "background.type = \"white\" (the default): not here");
}

TEST(Config, printed_toml_parses_back_to_the_same_values) {
  const Schema schema = TestSchema();
  Config c(schema);
  c.Set("background.white.mean=0.1");
  c.Set("signal.offset=[1e-300, 3.25]");
  c.Set("file.path=with \"quotes\" and \\ backslash");
  const std::string text = c.ToToml();
  Config back(schema);
  back.MergeFile(WriteTemp("stereobs_config_roundtrip.toml", text));
  for (const KeySpec& spec : schema.keys())
    EXPECT_EQ(back.Get(spec.key), c.Get(spec.key)) << spec.key;
  EXPECT_NE(text.find("# Crosstalk (a number in [0, 1))"), std::string::npos) << text;
}

}  // namespace
}  // namespace stereobs
