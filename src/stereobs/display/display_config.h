// The configuration keys of the display stage ([display]) and the factory that reads them.
#pragma once

#include "stereobs/core/config.h"
#include "stereobs/display/display_model.h"

namespace stereobs::display {

void AddDisplayKeys(Schema& schema);

// Checks what single keys cannot: Lmin below Lmax, a supported bit depth, one way of giving
// the crosstalk. Reads the [display] table only; `seed` is the study's (display noise).
DisplayModel CreateDisplayModel(const Config& config, uint64_t seed);

// The display's pixel pitch in mm: the profile's where it gives one, else display.pixel_pitch.
double DisplayPixelPitch(const Config& config);

}  // namespace stereobs::display
