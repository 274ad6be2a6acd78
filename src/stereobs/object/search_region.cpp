#include "stereobs/object/search_region.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/core/random.h"
#include "stereobs/object/image_key.h"
#include "stereobs/object/object_config.h"

namespace stereobs::object {

std::array<double, 3> SearchLocation(uint64_t seed, uint32_t index,
                                     const std::array<double, 3>& nominal,
                                     const SearchRegion& region) {
  const RandomStream s{seed, Stream::kSearchLocations, static_cast<uint32_t>(Hypothesis::kPresent),
                       index};
  const double l = region.lateral;
  return {nominal[0] + l * (2 * s.UniformAt(0) - 1), nominal[1] + l * (2 * s.UniformAt(1) - 1),
          nominal[2] + region.depth[0] + (region.depth[1] - region.depth[0]) * s.UniformAt(2)};
}

std::vector<std::array<double, 3>> CandidateGrid(const std::array<double, 3>& nominal,
                                                 const SearchRegion& region, double lateral_step,
                                                 double depth_step) {
  STEREOBS_CHECK(region.lateral >= 0 && region.depth[1] >= region.depth[0]);
  STEREOBS_CHECK(lateral_step > 0 && depth_step > 0);
  // A hair of slack, so that an extent that is a whole number of steps keeps its end.
  const double slack = 1e-9;
  const int64_t k = static_cast<int64_t>(std::floor(region.lateral / lateral_step + slack));
  const int64_t m =
      static_cast<int64_t>(std::floor((region.depth[1] - region.depth[0]) / depth_step + slack));
  std::vector<std::array<double, 3>> grid;
  for (int64_t z = 0; z <= m; ++z)
    for (int64_t y = -k; y <= k; ++y)
      for (int64_t x = -k; x <= k; ++x)
        grid.push_back({nominal[0] + static_cast<double>(x) * lateral_step,
                        nominal[1] + static_cast<double>(y) * lateral_step,
                        nominal[2] + region.depth[0] + static_cast<double>(z) * depth_step});
  return grid;
}

namespace {

std::array<double, 3> Nominal(const Config& c) {
  return {c.GetFloat("signal.offset_x"), c.GetFloat("signal.offset_y"), c.GetFloat("signal.depth")};
}

// The configuration with the signal's centre at `at` (offset_x, offset_y, depth).
Config Moved(const Config& config, const std::array<double, 3>& at) {
  Config moved = config;
  const char* keys[3] = {"signal.offset_x", "signal.offset_y", "signal.depth"};
  for (int a = 0; a < 3; ++a) {
    char value[64];
    std::snprintf(value, sizeof value, "%s=%.17g", keys[a], at[a]);
    moved.Set(value);
  }
  return moved;
}

}  // namespace

std::shared_ptr<const Signal> SearchSignal(const Config& config, const Extent3& extent,
                                           const SearchRegion& region, uint64_t seed,
                                           uint32_t index) {
  return CreateSignal(Moved(config, SearchLocation(seed, index, Nominal(config), region)), extent);
}

void CheckSearchRegion(const Config& config, const Extent3& extent, const SearchRegion& region) {
  const std::array<double, 3> n = Nominal(config);
  for (int corner = 0; corner < 8; ++corner) {
    const std::array<double, 3> at = {n[0] + (corner & 1 ? region.lateral : -region.lateral),
                                      n[1] + (corner & 2 ? region.lateral : -region.lateral),
                                      n[2] + region.depth[corner & 4 ? 1 : 0]};
    try {
      CreateSignal(Moved(config, at), extent);
    } catch (const Error& e) {
      char where[96];
      std::snprintf(where, sizeof where, "(offset %g, %g, depth %g)", at[0], at[1], at[2]);
      throw Error(std::string("the search region reaches outside the volume at ") + where + ": " +
                  e.what());
    }
  }
}

}  // namespace stereobs::object
