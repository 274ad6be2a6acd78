#include "stereobs/io/render_metadata.h"

#include "stereobs/core/vec.h"

namespace stereobs::io {
namespace {

nlohmann::json MatrixJson(const Mat4& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& row : m.m) rows.push_back(row);
  return rows;
}

}  // namespace

nlohmann::json RenderMetadata(const render::RenderSetup& setup,
                              const render::RenderCounters& counters) {
  const render::StereoRig& rig = setup.rig;
  const render::RigParams& p = rig.params();
  nlohmann::json doc;
  doc["camera"] = {{"width", p.width},
                   {"height", p.height},
                   {"fov_y_degrees", Degrees(p.fov_y)},
                   {"fov_x_degrees", Degrees(rig.HorizontalFov())},
                   {"focal_distance", p.focal_distance},
                   {"convergence_z", p.convergence_z},
                   {"eye_separation", p.eye_separation},
                   {"stereo_angle_degrees", Degrees(rig.StereoAngle())},
                   {"method", render::StereoMethodName(p.method)},
                   {"delta_pixels", rig.Delta()}};
  nlohmann::json eyes;
  for (const auto& [name, eye] :
       {std::pair{"left", render::Eye::kLeft}, {"right", render::Eye::kRight}}) {
    const render::Camera cam = rig.OffAxisEye(eye);
    const Vec3 position = rig.EyePosition(eye);
    eyes[name] = {{"position", {position.x, position.y, position.z}},
                  {"projection", MatrixJson(cam.projection())}};
  }
  doc["eyes"] = eyes;
  doc["render"] = {{"mode", render::CompositeModeName(setup.caster.settings().mode)},
                   {"step", setup.caster.settings().step},
                   {"termination", setup.caster.settings().termination},
                   {"transfer", setup.caster.transfer().Name()}};
  doc["counters"] = {{"rays", counters.rays},
                     {"rays_hit", counters.rays_hit},
                     {"samples", counters.samples},
                     {"samples_saved_by_early_termination", counters.samples_saved}};
  return doc;
}

nlohmann::json SignalMetadata(const object::Signal& signal, const Extent3& extent,
                              const render::StereoRig& rig, const object::ImageKey& key) {
  const Vec3 world = VoxelToWorld(signal.Centre(), extent);
  const auto pl = rig.OffAxisEye(render::Eye::kLeft).Project(world);
  const auto pr = rig.OffAxisEye(render::Eye::kRight).Project(world);
  return {{"type", signal.Name()},
          {"present", key.hypothesis == object::Hypothesis::kPresent},
          {"centre_world", {world.x, world.y, world.z}},
          {"pixel_left", pl},
          {"pixel_right", pr},
          {"disparity_pixels", pr[0] - pl[0]}};
}

}  // namespace stereobs::io
