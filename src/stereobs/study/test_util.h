// Helpers shared by the study tests.
#pragma once

#include <Eigen/Dense>

#include "stereobs/core/grid.h"
#include "stereobs/render/render_config.h"
#include "stereobs/render/volume_sampler.h"

namespace stereobs::study::testing {

// The linear render operator A of an x-ray setup over `window` of both eyes: row p < w h is
// pixel p of the left eye's window (row by row), row w h + p the right eye's; column n is the
// image of a unit impulse at voxel n (x fastest) over a zero volume. Only the voxels the
// window's rays read are rendered (RayCaster::Footprint), each in a region of those voxels
// alone, which renders the window as the whole volume does; the other columns are zero.
inline Eigen::MatrixXd WindowOperator(const render::RenderSetup& setup,
                                      const render::PixelWindow& window, const Extent3& e) {
  const int64_t per_eye = window.width * window.height;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(2 * per_eye, e.Count());
  const object::VoxelBox reach = setup.caster.Footprint(setup.rig, window, e);
  const Extent3 re{reach.hi[0] - reach.lo[0], reach.hi[1] - reach.lo[1], reach.hi[2] - reach.lo[2]};
  Grid3<float> region(re, 0.0f);
  region.PlaceIn(reach.lo, e);
  for (int64_t k = 0; k < re.nz; ++k)
    for (int64_t j = 0; j < re.ny; ++j)
      for (int64_t i = 0; i < re.nx; ++i) {
        region(i, j, k) = 1.0f;
        const render::StereoPair pair =
            setup.caster.RenderStereo(render::Pad(object::Volume(region)), setup.rig, window);
        region(i, j, k) = 0.0f;
        const int64_t n = (reach.lo[0] + i) + e.nx * ((reach.lo[1] + j) + e.ny * (reach.lo[2] + k));
        for (int64_t p = 0; p < per_eye; ++p) {
          a(p, n) = pair.left(p % window.width, p / window.width);
          a(per_eye + p, n) = pair.right(p % window.width, p / window.width);
        }
      }
  return a;
}

}  // namespace stereobs::study::testing
