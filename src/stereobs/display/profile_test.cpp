#include "stereobs/display/profile.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "stereobs/core/random.h"
#include "stereobs/core/test_support.h"
#include "stereobs/display/display_config.h"
#include "stereobs/display/display_model.h"
#include "stereobs/display/test_util.h"

namespace stereobs::display {
namespace {

using stereobs::testing::ErrorOf;
using testing::FromSets;
using testing::kKey;

// A pair of random gray levels in [0, 1], different in each eye.
render::StereoPair RandomPair(int64_t w = 9, int64_t h = 7) {
  CounterRng rng(RandomStream{4, Stream::kImagingNoise, 0, 0});
  render::StereoPair p{Image<float>(w, h), Image<float>(w, h)};
  for (Image<float>* image : {&p.left, &p.right})
    for (int64_t n = 0; n < image->size(); ++n)
      image->data()[n] = static_cast<float>(rng.Uniform());
  return p;
}

std::string WriteProfile(const std::string& name, const std::string& text) {
  const std::filesystem::path dir = std::filesystem::path(STEREOBS_TEST_TMP) / "profiles";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / (name + ".toml")).string();
  std::ofstream(path) << text;
  return path;
}

constexpr const char* kHeader = "name = \"test\"\nsource = \"made up for a test\"\n";

TEST(DisplayProfile, constant_crosstalk_is_todays_crosstalk_in_luminance_bit_for_bit) {
  const std::string path =
      WriteProfile("constant", std::string(kHeader) +
                                   "technology = \"passive\"\n"
                                   "[luminance]\nmodel = \"gsdf\"\nl_min = 0.5\nl_max = 350.0\n"
                                   "[crosstalk]\nbeta_left = 0.05\nbeta_right = 0.08\n");
  const DisplayModel profile = FromSets({"display.profile=\"" + path + "\"", "display.bits=8"});
  const DisplayModel keys =
      FromSets({"display.crosstalk_left=0.05", "display.crosstalk_right=0.08",
                "display.luminance=\"gsdf\"", "display.bits=8", "display.technology=\"passive\""});
  const render::StereoPair in = RandomPair();
  const render::StereoPair a = profile.Apply(in, kKey), b = keys.Apply(in, kKey);
  EXPECT_EQ(a.left, b.left);
  EXPECT_EQ(a.right, b.right);
  EXPECT_STREQ(profile.Units(), "cd/m^2");
}

TEST(DisplayProfile, a_measured_table_sampling_the_gsdf_reproduces_the_gsdf) {
  // The GSDF at every 8-bit gray level: with 8-bit gray levels every pixel lands on a sample.
  const LuminanceResponse gsdf = LuminanceResponse::Gsdf(0.5, 350);
  std::string gray = "gray = [", left = "left = [";
  for (int k = 0; k <= 255; ++k) {
    char g[64], l[64];
    std::snprintf(g, sizeof g, "%s%.17g", k ? ", " : "", k / 255.0);
    std::snprintf(l, sizeof l, "%s%.17g", k ? ", " : "", gsdf(k / 255.0));
    gray += g, left += l;
  }
  const std::string path = WriteProfile(
      "gsdf_table", std::string(kHeader) + "[luminance]\n" + gray + "]\n" + left + "]\n");
  const DisplayModel table = FromSets({"display.profile=\"" + path + "\"", "display.bits=8"});
  const DisplayModel keys = FromSets({"display.luminance=\"gsdf\"", "display.bits=8"});
  const render::StereoPair in = RandomPair();
  const render::StereoPair a = table.Apply(in, kKey), b = keys.Apply(in, kKey);
  for (int64_t n = 0; n < a.left.size(); ++n) {
    EXPECT_NEAR(a.left.data()[n], b.left.data()[n], 1e-6 * b.left.data()[n]);
    EXPECT_NEAR(a.right.data()[n], b.right.data()[n], 1e-6 * b.right.data()[n]);
  }
}

TEST(DisplayProfile, gray_to_gray_crosstalk_is_bilinear_and_may_be_negative) {
  const DisplayProfile p = ParseDisplayProfile(
      std::string(kHeader) +
          "[luminance]\ngray = [0.0, 1.0]\nleft = [1.0, 101.0]\nright = [2.0, 202.0]\n"
          "[crosstalk]\nintended = [0.0, 1.0]\nunintended = [0.0, 0.5, 1.0]\n"
          "left = [[0.0, 1.0, 4.0], [0.0, -2.0, -6.0]]\n"
          "right = [[0.0, 0.5, 1.0], [0.0, 0.5, 1.0]]\n",
      "inline");
  ASSERT_TRUE(p.table.has_value());
  const CrosstalkTable& t = (*p.table)[0];
  EXPECT_EQ(t(0, 1), 4.0);
  EXPECT_EQ(t(1, 1), -6.0);
  EXPECT_DOUBLE_EQ(t(0.5, 0.5), (1.0 - 2.0) / 2);
  EXPECT_DOUBLE_EQ(t(0.25, 0.75), 0.75 * 2.5 + 0.25 * -4.0);
  // Through the display: the left eye at gray 1 with the right at gray 1 sees 101 - 6.
  DisplayParams params;
  params.profile = p;
  const DisplayModel d(params, 1);
  render::StereoPair pair{Image<float>(1, 1), Image<float>(1, 1)};
  pair.left(0, 0) = 1;
  pair.right(0, 0) = 1;
  const render::StereoPair out = d.Apply(pair, kKey);
  EXPECT_EQ(out.left(0, 0), 95.0f);
  EXPECT_EQ(out.right(0, 0), 203.0f);
}

TEST(DisplayProfile, negative_light_is_clamped_to_zero_and_counted) {
  // beta -0.5 on a gamma display: the left eye at black beside a white right eye would see
  // 1 - 0.5 (101 - 1) = -49 cd/m^2 from the screen; it sees 0, then the ambient light.
  const DisplayProfile p = ParseDisplayProfile(
      std::string(kHeader) +
          "ambient = 2.0\n[luminance]\nmodel = \"gamma\"\ngamma = 1.0\nl_min = 1.0\n"
          "l_max = 101.0\n[crosstalk]\nbeta_left = -0.5\nbeta_right = -0.5\n",
      "inline");
  DisplayParams params;
  params.profile = p;
  const DisplayModel d(params, 1);
  render::StereoPair pair{Image<float>(3, 1), Image<float>(3, 1)};
  // Pixel 0: left black, right white (left clamped); 1: both mid-gray (neither: 51 - 25);
  // 2: left white, right black (right clamped).
  pair.left(0, 0) = 0, pair.right(0, 0) = 1;
  pair.left(1, 0) = 0.5f, pair.right(1, 0) = 0.5f;
  pair.left(2, 0) = 1, pair.right(2, 0) = 0;
  int64_t clamped = 0;
  const render::StereoPair out = d.Apply(pair, kKey, &clamped);
  EXPECT_EQ(clamped, 2);
  EXPECT_EQ(out.left(0, 0), 2.0f);  // 0 from the screen, + ambient
  EXPECT_EQ(out.right(2, 0), 2.0f);
  EXPECT_NEAR(out.left(1, 0), 51 - 0.5 * 50 + 2, 1e-4);
  EXPECT_NEAR(out.right(0, 0), 101 - 0.5 * 0 + 2, 1e-4);
  EXPECT_NEAR(out.left(2, 0), 101 + 2, 1e-4);
  for (int64_t x = 0; x < 3; ++x) {
    EXPECT_GE(out.left(x, 0), 2.0f);
    EXPECT_GE(out.right(x, 0), 2.0f);
  }
  // Without the count the same pixels come out.
  const render::StereoPair again = d.Apply(pair, kKey);
  EXPECT_EQ(again.left, out.left);
  EXPECT_EQ(again.right, out.right);
}

TEST(DisplayProfile, ambient_glasses_and_rows_act_as_documented) {
  const DisplayProfile p = ParseDisplayProfile(
      std::string(kHeader) +
          "ambient = 2.0\n[glasses]\ntransmission_left = 0.5\ntransmission_right = 0.25\n"
          "[luminance]\nmodel = \"gamma\"\ngamma = 1.0\nl_min = 1.0\nl_max = 101.0\n"
          "[crosstalk]\nbeta_left = 0.1\nbeta_right = 0.1\n"
          "rows = [0.0, 1.0]\nrow_scale_left = [0.0, 2.0]\nrow_scale_right = [1.0, 1.0]\n",
      "inline");
  DisplayParams params;
  params.profile = p;
  const DisplayModel d(params, 1);
  render::StereoPair pair{Image<float>(1, 3), Image<float>(1, 3)};
  for (int64_t y = 0; y < 3; ++y) pair.left(0, y) = 0.5f, pair.right(0, y) = 1.0f;
  const render::StereoPair out = d.Apply(pair, kKey);
  // L_e = T_e (R_e(g_e) + s_e(y) beta (R_o(g_o) - R_o(0)) + A), rows 0, 1/2, 1 of the screen.
  for (int64_t y = 0; y < 3; ++y) {
    const double scale = static_cast<double>(y);  // 0, 1, 2 at fractions 0, 0.5, 1
    EXPECT_NEAR(out.left(0, y), 0.5 * (51 + scale * 0.1 * 100 + 2), 1e-4) << y;
    EXPECT_NEAR(out.right(0, y), 0.25 * (101 + 0.1 * 50 + 2), 1e-4) << y;
  }
}

TEST(DisplayProfile, bad_profiles_are_errors_naming_the_key_and_line) {
  auto error = [](const std::string& body) {
    return ErrorOf([&] { ParseDisplayProfile(std::string(kHeader) + body, "bad.toml"); });
  };
  const std::string lum = "[luminance]\ngray = [0.0, 0.5, 1.0]\nleft = [1.0, 50.0, 100.0]\n";
  std::string m = error("[luminance]\ngray = [0.0, 0.5, 1.0]\nleft = [1.0, 60.0, 50.0]\n");
  EXPECT_NE(m.find("bad.toml:5"), std::string::npos) << m;
  EXPECT_NE(m.find("luminance.left must rise with the gray level"), std::string::npos) << m;
  m = error("[luminance]\ngray = [0.0, 0.5, 1.0]\nleft = [1.0, nan, 100.0]\n");
  EXPECT_NE(m.find("luminance.left must be a finite number"), std::string::npos) << m;
  m = error("[luminance]\ngray = [0.0, 0.5, 1.0]\nleft = [1.0, 100.0]\n");
  EXPECT_NE(m.find("has 2 values for 3 gray levels"), std::string::npos) << m;
  m = error("[luminance]\ngray = [0.2, 1.0]\nleft = [1.0, 100.0]\n");
  EXPECT_NE(m.find("must run from gray level 0 to 1"), std::string::npos) << m;
  m = error(lum +
            "[crosstalk]\nintended = [0.0, 1.0]\nunintended = [0.0, 1.0]\n"
            "left = [[0.0, 1.0], [0.0]]\nright = [[0.0, 1.0], [0.0, 1.0]]\n");
  EXPECT_NE(m.find("crosstalk.left row 2 has 1 values; each row needs 2"), std::string::npos) << m;
  m = error(lum +
            "[crosstalk]\nintended = [0.0, 1.0]\nunintended = [0.0, 1.0]\n"
            "left = [[0.0, 1.0]]\nright = [[0.0, 1.0], [0.0, 1.0]]\n");
  EXPECT_NE(m.find("must be a list of 2 rows"), std::string::npos) << m;
  m = error(lum + "[crosstalk]\nbeta_left = 0.1\nintended = [0.0, 1.0]\n");
  EXPECT_NE(m.find("two models"), std::string::npos) << m;
  m = error(lum + "[crosstalk]\nrows = [0.0, 1.0]\nrow_scale_left = [1.0]\n");
  EXPECT_NE(m.find("row_scale_left has 1 values for 2 rows"), std::string::npos) << m;
  m = error(lum + "[glasses]\ntransmision_left = 0.4\n");
  EXPECT_NE(m.find("unknown key 'glasses.transmision_left'"), std::string::npos) << m;
  m = error(lum + "[glasses]\ntransmission_left = 0.0\n");
  EXPECT_NE(m.find("must be in (0, 1]"), std::string::npos) << m;
  m = ErrorOf([] { ParseDisplayProfile("[luminance]\nmodel = \"gsdf\"\n", "x.toml"); });
  EXPECT_NE(m.find("name is missing"), std::string::npos) << m;
  m = ErrorOf([] { ReadDisplayProfile("no_such_display"); });
  EXPECT_NE(m.find("shipped profiles: active_shutter, negative_crosstalk, passive_polarized"),
            std::string::npos)
      << m;
}

TEST(DisplayProfile, shipped_profiles_read_and_keys_they_replace_are_refused) {
  ASSERT_EQ(
      ShippedDisplayProfiles(),
      (std::vector<std::string>{"active_shutter", "negative_crosstalk", "passive_polarized"}));
  for (const std::string& name : ShippedDisplayProfiles()) {
    const DisplayProfile p = ReadDisplayProfile(name);
    EXPECT_FALSE(p.name.empty());
    EXPECT_FALSE(p.source.empty());
  }
  EXPECT_TRUE(ReadDisplayProfile("negative_crosstalk").table.has_value());
  EXPECT_LT((*ReadDisplayProfile("negative_crosstalk").table)[0](1, 0), 0);
  EXPECT_TRUE(ReadDisplayProfile("active_shutter").HasRowScale());
  std::string m = ErrorOf([] {
    FromSets({"display.profile=\"passive_polarized\"", "display.crosstalk=0.1"});
  });
  EXPECT_NE(m.find("display.crosstalk"), std::string::npos) << m;
  EXPECT_NE(m.find("is given by display.profile"), std::string::npos) << m;
  m = ErrorOf([] {
    FromSets({"display.profile=\"passive_polarized\"", "display.technology=\"active\""});
  });
  EXPECT_NE(m.find("is also set by display.profile"), std::string::npos) << m;
  const DisplayModel d = FromSets({"display.profile=\"passive_polarized\""});
  EXPECT_EQ(d.params().technology, Technology::kPassive);
  EXPECT_EQ(d.params().bits, 8);
  EXPECT_NE(d.Describe().find("profile 'Passive polarized LCD"), std::string::npos);
}

}  // namespace
}  // namespace stereobs::display
