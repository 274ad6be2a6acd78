#include "stereobs/display/display_model.h"

#include <gtest/gtest.h>

#include <cmath>

#include "stereobs/core/parallel.h"
#include "stereobs/core/test_support.h"
#include "stereobs/display/display_config.h"
#include "stereobs/display/test_util.h"

namespace stereobs::display {
namespace {

using stereobs::testing::ErrorOf;
using testing::FromSets;
using testing::kKey;

// A pair with distinct, known values: left (x, y) = (x + 10 y) / 100, right = 1 - left.
render::StereoPair KnownPair(int64_t w = 6, int64_t h = 5) {
  render::StereoPair p{Image<float>(w, h), Image<float>(w, h)};
  for (int64_t y = 0; y < h; ++y)
    for (int64_t x = 0; x < w; ++x) {
      p.left(x, y) = static_cast<float>(x + 10 * y) / 100.0f;
      p.right(x, y) = 1.0f - p.left(x, y);
    }
  return p;
}

TEST(Display, identity_chain_returns_its_input_bit_for_bit) {
  const DisplayModel d = FromSets({});
  EXPECT_TRUE(d.IsIdentity());
  render::StereoPair p = KnownPair();
  p.left(0, 0) = 1.75f;  // out of [0, 1]: not clipped either
  const render::StereoPair out = d.Apply(p, kKey);
  EXPECT_EQ(out.left, p.left);
  EXPECT_EQ(out.right, p.right);
  EXPECT_EQ(d.Describe(), "identity");
}

TEST(Display, crosstalk_follows_eq_3_and_4_per_eye) {
  const render::StereoPair g = KnownPair();
  const DisplayModel d = FromSets({"display.crosstalk_left=0.1", "display.crosstalk_right=0.25"});
  const render::StereoPair L = d.Apply(g, kKey);
  for (int64_t y = 0; y < 5; ++y)
    for (int64_t x = 0; x < 6; ++x) {
      EXPECT_FLOAT_EQ(L.left(x, y), g.left(x, y) + 0.1f * g.right(x, y));
      EXPECT_FLOAT_EQ(L.right(x, y), g.right(x, y) + 0.25f * g.left(x, y));
    }
  // Values above 1 stay: nothing clips unless display.bits asks for it.
  render::StereoPair bright{Image<float>(1, 1, 0.95f), Image<float>(1, 1, 0.9f)};
  EXPECT_FLOAT_EQ(d.Apply(bright, kKey).left(0, 0), 0.95f + 0.1f * 0.9f);
  const DisplayModel both = FromSets({"display.crosstalk=0.2"});
  EXPECT_FLOAT_EQ(both.Apply(g, kKey).right(1, 1), g.right(1, 1) + 0.2f * g.left(1, 1));
}

TEST(Display, crosstalk_below_one_is_an_invertible_linear_map) {
  // [L_l; L_r] = [[1, b_l], [b_r, 1]] [g_l; g_r] has determinant 1 - b_l b_r > 0: the pair is
  // recovered exactly up to rounding, which is why a Hotelling observer on both full images
  // cannot lose SNR to it (docs/display.md).
  const render::StereoPair g = KnownPair();
  const double bl = 0.3, br = 0.6;
  render::StereoPair L = g;
  ApplyCrosstalk(L, bl, br);
  const double det = 1 - bl * br;
  for (int64_t n = 0; n < g.left.size(); ++n) {
    const double l = L.left.data()[n], r = L.right.data()[n];
    EXPECT_NEAR((l - bl * r) / det, g.left.data()[n], 1e-6);
    EXPECT_NEAR((r - br * l) / det, g.right.data()[n], 1e-6);
  }
}

TEST(Display, quantization_is_exact_at_the_boundaries) {
  Image<float> img(8, 1);
  const float v[] = {-0.5f, 0.0f, 0.49f / 255, 0.51f / 255, 127.5f / 255, 1.0f, 1.5f, 0.5f};
  for (int64_t x = 0; x < 8; ++x) img(x, 0) = v[x];
  QuantizeToBits(img, 8);
  EXPECT_EQ(img(0, 0), 0.0f);  // clipped below
  EXPECT_EQ(img(1, 0), 0.0f);
  EXPECT_EQ(img(2, 0), 0.0f);                             // rounds down
  EXPECT_EQ(img(3, 0), static_cast<float>(1.0 / 255));    // rounds up
  EXPECT_EQ(img(4, 0), static_cast<float>(128.0 / 255));  // halves up
  EXPECT_EQ(img(5, 0), 1.0f);
  EXPECT_EQ(img(6, 0), 1.0f);  // clipped above
  EXPECT_EQ(img(7, 0), static_cast<float>(128.0 / 255));
  Image<float> ten(1, 1, 0.5f);
  QuantizeToBits(ten, 10);
  EXPECT_EQ(ten(0, 0), static_cast<float>(512.0 / 1023));
  // Every output is one of the 2^bits levels.
  Image<float> ramp(1000, 1);
  for (int64_t x = 0; x < 1000; ++x) ramp(x, 0) = static_cast<float>(x) / 999.0f;
  QuantizeToBits(ramp, 8);
  for (int64_t x = 0; x < 1000; ++x) {
    const double level = ramp(x, 0) * 255.0;
    EXPECT_NEAR(level, std::round(level), 1e-4);
  }
}

TEST(Gsdf, matches_the_standards_table) {
  // PS3.14 Annex B: j = 1, 512, 1023.
  EXPECT_NEAR(GsdfLuminance(1), 0.0500, 0.00005);
  EXPECT_NEAR(GsdfLuminance(512), 130.07, 0.005);
  EXPECT_NEAR(GsdfLuminance(1023), 3993.4, 0.5);
}

TEST(Gsdf, is_increasing_over_its_range_and_beyond) {
  // From j = 1 (0.05 cd/m^2) up; below j = 1 the rational function has a pole.
  double previous = 0;
  for (double j = 1; j <= 5000; j *= 1.01) {
    const double l = GsdfLuminance(j);
    ASSERT_GT(l, previous) << j;
    previous = l;
  }
}

TEST(Gsdf, inverse_round_trips_and_agrees_with_the_standards_polynomial) {
  for (double j : {1.0, 2.5, 100.0, 512.0, 800.0, 1023.0}) {
    EXPECT_NEAR(GsdfJnd(GsdfLuminance(j)), j, 1e-6 * j) << j;
    EXPECT_NEAR(GsdfJndPolynomial(GsdfLuminance(j)), j, 0.6) << j;
  }
}

TEST(Gsdf, calibrated_display_is_monotonic_and_hits_lmin_and_lmax) {
  const LuminanceResponse r = LuminanceResponse::Gsdf(0.5, 350);
  EXPECT_EQ(r(0.0), 0.5);
  EXPECT_EQ(r(1.0), 350.0);
  EXPECT_NEAR(r(1e-9), 0.5, 1e-6);
  EXPECT_NEAR(r(1 - 1e-9), 350, 1e-4);
  double previous = 0;
  for (int g = 0; g <= 255; ++g) {
    const double l = r(g / 255.0);
    EXPECT_GT(l, previous);
    previous = l;
  }
  // Equal gray steps are equal JND steps.
  const double j0 = GsdfJnd(r(0.25)), j1 = GsdfJnd(r(0.5)), j2 = GsdfJnd(r(0.75));
  EXPECT_NEAR(j1 - j0, j2 - j1, 1e-6);
}

TEST(Gamma, response_is_the_power_law_between_lmin_and_lmax) {
  const LuminanceResponse r = LuminanceResponse::Gamma(2.2, 1, 201);
  EXPECT_EQ(r(0), 1);
  EXPECT_EQ(r(1), 201);
  EXPECT_NEAR(r(0.5), 1 + 200 * std::pow(0.5, 2.2), 1e-12);
}

TEST(Display, crosstalk_in_luminance_adds_light_above_black) {
  const render::StereoPair g = KnownPair();
  const DisplayModel d = FromSets({"display.crosstalk=0.1", "display.luminance=gamma",
                                   "display.l_min=1", "display.l_max=101", "display.gamma=1"});
  const render::StereoPair L = d.Apply(g, kKey);
  for (int64_t n = 0; n < g.left.size(); ++n) {
    const double ll = 1 + 100.0 * g.left.data()[n], lr = 1 + 100.0 * g.right.data()[n];
    EXPECT_NEAR(L.left.data()[n], ll + 0.1 * (lr - 1), 1e-4);
    EXPECT_NEAR(L.right.data()[n], lr + 0.1 * (ll - 1), 1e-4);
  }
}

TEST(Display, passive_mode_halves_the_distinct_rows) {
  const render::StereoPair g = KnownPair(4, 6);
  const render::StereoPair repeat =
      FromSets({"display.technology=passive", "display.passive_fill=repeat"}).Apply(g, kKey);
  for (int64_t y = 0; y < 6; ++y)
    for (int64_t x = 0; x < 4; ++x) {
      EXPECT_EQ(repeat.left(x, y), g.left(x, y - y % 2));  // rows 0, 2, 4 each shown twice
      EXPECT_EQ(repeat.right(x, y), g.right(x, y | 1));    // rows 1, 3, 5
    }
  const render::StereoPair black = FromSets({"display.technology=passive"}).Apply(g, kKey);
  for (int64_t x = 0; x < 4; ++x) {
    EXPECT_EQ(black.left(x, 1), 0.0f);
    EXPECT_EQ(black.left(x, 2), g.left(x, 2));
    EXPECT_EQ(black.right(x, 0), 0.0f);
    EXPECT_EQ(black.right(x, 3), g.right(x, 3));
  }
}

TEST(Display, active_mode_scales_by_the_duty_factor) {
  const render::StereoPair g = KnownPair();
  const render::StereoPair L =
      FromSets({"display.technology=active", "display.duty=0.4"}).Apply(g, kKey);
  for (int64_t n = 0; n < g.left.size(); ++n)
    EXPECT_FLOAT_EQ(L.left.data()[n], 0.4f * g.left.data()[n]);
}

TEST(Display, noise_has_its_mean_and_variance_and_ignores_the_thread_count) {
  const render::StereoPair g{Image<float>(200, 150, 0.5f), Image<float>(200, 150, 0.5f)};
  const DisplayModel d = FromSets({"display.noise_stddev=0.02"});
  render::StereoPair one, two;
  {
    ThreadLimit limit(1);
    one = d.Apply(g, kKey);
  }
  {
    ThreadLimit limit(2);
    two = d.Apply(g, kKey);
  }
  EXPECT_EQ(one.left, two.left);
  EXPECT_EQ(one.right, two.right);
  double sum = 0, sum2 = 0, cross = 0;
  const double n = 2.0 * 200 * 150;
  for (const auto* img : {&one.left, &one.right})
    for (int64_t k = 0; k < img->size(); ++k) {
      const double e = img->data()[k] - 0.5;
      sum += e;
      sum2 += e * e;
    }
  for (int64_t k = 0; k < one.left.size(); ++k)
    cross += (one.left.data()[k] - 0.5) * (one.right.data()[k] - 0.5);
  EXPECT_NEAR(sum / n, 0, 5 * 0.02 / std::sqrt(n));
  EXPECT_NEAR(sum2 / n, 0.0004, 5 * 0.0004 * std::sqrt(2 / n));
  EXPECT_NEAR(cross / (n / 2), 0, 5 * 0.0004 / std::sqrt(n / 2));  // eyes independent
  // Another image gets other noise.
  EXPECT_NE(d.Apply(g, {object::Hypothesis::kPresent, 4}).left, one.left);
}

TEST(DisplayConfig, bad_input_is_an_error_naming_the_field) {
  std::string m = ErrorOf([] { FromSets({"display.crosstalk=1.5"}); });
  EXPECT_NE(m.find("display.crosstalk must be a number in [0, 1], got 1.5"), std::string::npos)
      << m;
  m = ErrorOf([] { FromSets({"display.crosstalk=-0.1"}); });
  EXPECT_NE(m.find("display.crosstalk must be"), std::string::npos) << m;
  m = ErrorOf([] { FromSets({"display.luminance=gsdf", "display.l_min=400"}); });
  EXPECT_NE(m.find("display.l_min = 400.0: must be below display.l_max = 350.0"), std::string::npos)
      << m;
  m = ErrorOf([] { FromSets({"display.bits=9"}); });
  EXPECT_NE(m.find("display.bits = 9: supported bit depths are 8, 10 and 12"), std::string::npos)
      << m;
  m = ErrorOf([] { FromSets({"display.technology=holographic"}); });
  EXPECT_NE(m.find("display.technology must be one of \"none\", \"passive\", \"active\""),
            std::string::npos)
      << m;
  m = ErrorOf([] { FromSets({"display.crosstalk=0.1", "display.crosstalk_left=0.2"}); });
  EXPECT_NE(m.find("either display.crosstalk"), std::string::npos) << m;
}

}  // namespace
}  // namespace stereobs::display

namespace stereobs::display {
namespace {

TEST(Display, a_window_shows_what_the_whole_frame_shows_there) {
  // Passive rows go by the frame's row parity and display noise by the frame's pixel: a window
  // placed in the frame gets exactly the frame's pixels.
  const DisplayModel d = FromSets({"display.technology=passive", "display.noise_stddev=0.02",
                                   "display.crosstalk=0.1", "display.passive_fill=repeat"});
  const render::StereoPair frame = KnownPair(9, 8);
  const int64_t x0 = 2, y0 = 3, w = 5, h = 4;
  render::StereoPair window{Image<float>(w, h), Image<float>(w, h)};
  for (int64_t y = 0; y < h; ++y)
    for (int64_t x = 0; x < w; ++x) {
      window.left(x, y) = frame.left(x0 + x, y0 + y);
      window.right(x, y) = frame.right(x0 + x, y0 + y);
    }
  window.left.PlaceIn(x0, y0, 9, 8);
  window.right.PlaceIn(x0, y0, 9, 8);
  const render::StereoPair all = d.Apply(frame, kKey), part = d.Apply(window, kKey);
  EXPECT_EQ(part.left.x0(), x0);
  EXPECT_EQ(part.left.frame_width(), 9);
  // Repeated rows read the row above (left) or below (right), which a window lacks at its edges
  // (the study's window has a row to spare above and below).
  for (int64_t y = 1; y + 1 < h; ++y)
    for (int64_t x = 0; x < w; ++x) {
      EXPECT_EQ(part.left(x, y), all.left(x0 + x, y0 + y)) << x << "," << y;
      EXPECT_EQ(part.right(x, y), all.right(x0 + x, y0 + y)) << x << "," << y;
    }
}

}  // namespace
}  // namespace stereobs::display
