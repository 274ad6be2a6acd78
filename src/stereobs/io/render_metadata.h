// What a rendered stereo pair's meta.json says about its rendering: the camera and eyes, the
// signal's projection in each eye, the ray caster and its counters. Shared by `stereobs render`
// and the Python module's render().
#pragma once

#include <nlohmann/json.hpp>

#include "stereobs/core/grid.h"
#include "stereobs/object/image_key.h"
#include "stereobs/object/signal.h"
#include "stereobs/render/render_config.h"

namespace stereobs::io {

// "camera", "eyes", "render" (mode, step, termination, transfer) and "counters".
nlohmann::json RenderMetadata(const render::RenderSetup& setup,
                              const render::RenderCounters& counters);

// The signal's type, whether this image holds it, its world centre, and the pixel it projects
// to in each eye (off-axis) with the disparity between them.
nlohmann::json SignalMetadata(const object::Signal& signal, const Extent3& extent,
                              const render::StereoRig& rig, const object::ImageKey& key);

}  // namespace stereobs::io
