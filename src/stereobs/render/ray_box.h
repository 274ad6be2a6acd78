// Ray-box intersection by slabs (Kay & Kajiya 1986), robust in the manner of Williams et al.
// (2005): a direction component of zero (ray parallel to a face) is handled explicitly rather
// than through 0 * inf, so origins on a face and axis-parallel rays give the right answer.
#pragma once

#include "stereobs/core/vec.h"
#include "stereobs/render/camera.h"

namespace stereobs::render {

struct Box {
  Vec3 lo, hi;
};

// The world box of a volume of nx x ny x nz voxels centred at the origin (core/grid.h).
Box VolumeBox(double nx, double ny, double nz);

struct Interval {
  double enter = 0, exit = 0;  // ray parameters, enter <= exit when hit
  bool hit = false;
};

// The part of the ray (t >= 0) inside the closed box.
Interval IntersectBox(const Ray& ray, const Box& box);

}  // namespace stereobs::render
