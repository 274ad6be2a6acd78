#include "stereobs/render/render_config.h"

#include "stereobs/render/volume_sampler.h"

#include <cmath>
#include <sstream>

#include "stereobs/render/transfer_functions.h"

namespace stereobs::render {

void AddRenderKeys(Schema& s) {
  const RigParams rig;
  s.Int("camera.width", rig.width, "Image width of each eye, pixels").AtLeast(1).AtMost(16384);
  s.Int("camera.height", rig.height, "Image height of each eye, pixels").AtLeast(1).AtMost(16384);
  s.Float("camera.fov_y", Degrees(rig.fov_y), "Vertical field of view of each eye, degrees")
      .Above(0)
      .Below(180);
  s.Float("camera.focal_distance", rig.focal_distance,
          "f: distance from the eyes to the plane of zero parallax, voxels")
      .Above(0);
  s.Float("camera.convergence_z", rig.convergence_z,
          "World z of the plane of zero parallax (0: through the volume's centre), voxels");
  s.Float("camera.eye_separation", rig.eye_separation,
          "e: distance between the eyes, voxels; 0 is a mono camera")
      .AtLeast(0)
      .Optional();
  s.Float("camera.stereo_angle", 0.0,
          "Stereo angle 2 atan(e / 2f), degrees; when given (0 too) it sets e instead of "
          "eye_separation")
      .AtLeast(0)
      .Below(180)
      .Optional();
  s.String("camera.method", "off_axis",
           "Stereo method: asymmetric off-axis frusta, or parallel frusta trimmed by delta (eq 10)")
      .OneOf({"off_axis", "parallel_trim"});

  const RenderSettings r;
  s.Float("render.step", r.step, "Distance between samples along a ray, voxels").Above(0);
  s.String("render.sampling", "trilinear", "Interpolation between voxels (clamp to edge)")
      .OneOf({"trilinear", "nearest"});
  s.String("render.mode", "composite",
           "Front-to-back alpha compositing, maximum intensity projection, or linear x-ray sum")
      .OneOf({"composite", "mip", "xray"});
  s.Float("render.termination", r.termination,
          "Early ray termination once the remaining transmittance is below this; 0: off")
      .AtLeast(0)
      .Below(1);

  s.Bool("render.simd", true,
         "SIMD ray packets for 8-bit trilinear compositing with the paper's transfer function "
         "(bit-identical to the scalar loop); false forces the scalar loop");

  s.String("transfer.type", "paper",
           "Transfer function: the paper's (c = v/255, alpha = alpha0 v/255) or a table")
      .OneOf({"paper", "table"});
  s.Float("transfer.alpha0", 0.05, "alpha0 of the paper's transfer function").AtLeast(0).AtMost(1);
  s.FloatList("transfer.table_values", {0.0, 255.0}, "Gray levels of the table's control points")
      .AtLeast(0)
      .AtMost(255);
  s.FloatList("transfer.table_colors", {0.0, 1.0}, "Colors at the control points")
      .AtLeast(0)
      .AtMost(1);
  s.FloatList("transfer.table_opacities", {0.0, 0.05}, "Opacities at the control points")
      .AtLeast(0)
      .AtMost(1);
  s.Bool("transfer.opacity_correction", false,
         "Correct opacity for the step: alpha' = 1 - (1 - alpha)^(step / reference_step)");
  s.Float("transfer.reference_step", 0.25, "The step the transfer function's opacities are for")
      .Above(0);
}

namespace {

std::shared_ptr<const TransferFunction> CreateTransfer(const Config& c, double step) {
  std::shared_ptr<const TransferFunction> tf;
  if (c.GetString("transfer.type") == "paper") {
    tf = std::make_shared<PaperTransfer>(static_cast<float>(c.GetFloat("transfer.alpha0")));
  } else {
    const auto& v = c.GetFloatList("transfer.table_values");
    const auto& col = c.GetFloatList("transfer.table_colors");
    const auto& op = c.GetFloatList("transfer.table_opacities");
    if (v.empty()) c.Fail("transfer.table_values", "the table needs at least one control point");
    if (col.size() != v.size())
      c.Fail("transfer.table_colors",
             "needs one color per value (" + std::to_string(v.size()) + ")");
    if (op.size() != v.size())
      c.Fail("transfer.table_opacities",
             "needs one opacity per value (" + std::to_string(v.size()) + ")");
    for (size_t i = 1; i < v.size(); ++i)
      if (!(v[i] > v[i - 1])) c.Fail("transfer.table_values", "values must increase");
    auto to_float = [](const std::vector<double>& x) {
      return std::vector<float>(x.begin(), x.end());
    };
    tf = std::make_shared<TableTransfer>(to_float(v), to_float(col), to_float(op));
  }
  if (c.GetBool("transfer.opacity_correction"))
    tf = std::make_shared<OpacityCorrected>(tf, step, c.GetFloat("transfer.reference_step"));
  return tf;
}

}  // namespace

RenderSetup CreateRenderSetup(const Config& c, const Extent3& e) {
  RigParams p;
  p.width = c.GetInt("camera.width");
  p.height = c.GetInt("camera.height");
  p.fov_y = Radians(c.GetFloat("camera.fov_y"));
  p.focal_distance = c.GetFloat("camera.focal_distance");
  p.convergence_z = c.GetFloat("camera.convergence_z");
  p.method = ParseStereoMethod(c.GetString("camera.method"));
  const double angle = c.GetFloat("camera.stereo_angle");
  const bool angle_given = !c.IsDefault("camera.stereo_angle");
  if (angle_given) {
    if (!c.IsDefault("camera.eye_separation"))
      c.Fail("camera.stereo_angle", "give either camera.stereo_angle or camera.eye_separation");
    p.eye_separation = 2 * p.focal_distance * std::tan(Radians(angle) / 2);
  } else {
    p.eye_separation = c.GetFloat("camera.eye_separation");
  }

  // The eyes must be outside the volume, in front of its front face z = -nz/2.
  const double front = -static_cast<double>(e.nz) / 2;
  const double eye_z = p.convergence_z - p.focal_distance;
  if (!(eye_z < front)) {
    std::ostringstream m;
    m << "the eyes at z = " << eye_z
      << " would be inside or behind the volume (front face at z = " << front
      << "); focal_distance must exceed " << p.convergence_z - front;
    c.Fail("camera.focal_distance", m.str());
  }
  const StereoRig rig(p);
  if (p.method == StereoMethod::kParallelTrim) {
    const double delta = rig.Delta();
    const double whole = std::round(delta);
    if (std::fabs(delta - whole) > 1e-6 || whole < 0) {
      std::ostringstream m;
      m.precision(10);
      m << "parallel_trim needs a whole number of pixels delta = e w / (2 f tan(theta/2)), here "
        << delta << "; camera.eye_separation = " << p.eye_separation * whole / delta
        << " gives delta = " << whole << ", or use camera.method = \"off_axis\"";
      c.Fail(angle_given ? "camera.stereo_angle" : "camera.eye_separation", m.str());
    }
  }

  RenderSettings r;
  r.step = c.GetFloat("render.step");
  r.sampling =
      c.GetString("render.sampling") == "nearest" ? Sampling::kNearest : Sampling::kTrilinear;
  r.mode = ParseCompositeMode(c.GetString("render.mode"));
  r.termination = c.GetFloat("render.termination");
  r.simd = c.GetBool("render.simd");
  const double diagonal = std::sqrt(static_cast<double>(e.nx * e.nx + e.ny * e.ny + e.nz * e.nz));
  if (!(diagonal / r.step <= static_cast<double>(RayCaster::kMaxSamplesPerRay)))
    c.Fail("render.step", "the volume's diagonal would need " +
                              FormatConfigValue(diagonal / r.step) +
                              " samples per ray, more than the " +
                              std::to_string(RayCaster::kMaxSamplesPerRay) + " allowed");
  return {rig, RayCaster(r, CreateTransfer(c, r.step))};
}

uint64_t WholePairBytes(const RenderSetup& setup, const Extent3& volume_extent,
                        object::VoxelType type) {
  const uint64_t frame = static_cast<uint64_t>(setup.rig.params().width) *
                         static_cast<uint64_t>(setup.rig.params().height) * 4;
  return PaddedBytes(volume_extent, type, setup.caster.settings().simd) + 12 * frame;
}

}  // namespace stereobs::render
