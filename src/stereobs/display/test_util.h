// Helpers shared by the display tests.
#pragma once

#include <string>
#include <vector>

#include "stereobs/core/test_support.h"
#include "stereobs/display/display_config.h"
#include "stereobs/display/display_model.h"
#include "stereobs/object/image_key.h"

namespace stereobs::display::testing {

// A display model from the display stage's keys alone.
inline DisplayModel FromSets(const std::vector<std::string>& sets) {
  return CreateDisplayModel(
      stereobs::testing::ConfigOf(stereobs::testing::StageSchema<AddDisplayKeys>(), sets), 1);
}

// The image the display tests show: a present image, whose key seeds the display noise.
inline const object::ImageKey kKey{object::Hypothesis::kPresent, 3};

}  // namespace stereobs::display::testing
