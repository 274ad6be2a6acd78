#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.h"
#include "stereobs/core/error.h"
#include "stereobs/core/memory.h"
#include "stereobs/core/parallel.h"
#include "stereobs/display/display_config.h"
#include "stereobs/io/config_json.h"
#include "stereobs/io/npy.h"
#include "stereobs/io/output_directory.h"
#include "stereobs/io/png.h"
#include "stereobs/io/stereo_images.h"
#include "stereobs/object/object_config.h"
#include "stereobs/render/render_config.h"
#include "stereobs/render/transmittance.h"
#include "stereobs/render/volume_sampler.h"

namespace stereobs::app {
namespace {

using RenderOptions = ImageOptions;

nlohmann::json MatrixJson(const Mat4& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& row : m.m) rows.push_back(row);
  return rows;
}

void RunRender(const RenderOptions& o) {
  const Config config = o.common.Load();
  ThreadLimit threads(o.common.threads);
  const object::ObjectModel model = object::CreateObjectModel(config);
  const render::RenderSetup setup = render::CreateRenderSetup(config, model.extent());
  const display::DisplayModel display = display::CreateDisplayModel(config);
  const object::ImageKey key = o.Key();
  // The volume, its padded copy, and the frames: rendered, displayed, and their PNGs.
  const uint64_t frame_bytes = static_cast<uint64_t>(setup.rig.params().width) *
                               static_cast<uint64_t>(setup.rig.params().height) * 4;
  RequireMemory(
      model.PeakBytes() +
          render::PaddedBytes(model.extent(), model.voxel_type(), setup.caster.settings().simd) +
          12 * frame_bytes,
      "rendering one stereo pair", "lower volume.size or camera.width/height");
  io::OutputDirectory out = io::OutputDirectory::Open(o.out, o.force);
  const std::filesystem::path& dir = out.path();

  const object::Volume volume = model.Generate(key);
  render::RenderCounters counters;
  const auto start = std::chrono::steady_clock::now();
  const render::StereoPair pair = setup.caster.RenderStereo(volume, setup.rig, &counters);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  float scale = 1.0f;
  if (setup.caster.settings().mode == render::CompositeMode::kXray) {
    float peak = 0;
    for (const auto* img : {&pair.left, &pair.right})
      for (int64_t n = 0; n < img->size(); ++n) peak = std::max(peak, img->data()[n]);
    scale = peak > 0 ? 1.0f / peak : 1.0f;
  }
  io::WriteStereoPngs((dir / "").string(), pair.left, pair.right, scale);
  io::WriteImageNpy((dir / "left.npy").string(), pair.left);
  io::WriteImageNpy((dir / "right.npy").string(), pair.right);

  nlohmann::json displayed_files = nlohmann::json::array();
  io::PngScale displayed_png;
  if (!display.IsIdentity()) {
    // What reaches each eye. PNGs show luminance over the pair's own range, or gray levels as
    // they are.
    const render::StereoPair shown = display.Apply(pair, key);
    if (display.params().luminance) displayed_png = io::OwnRange(shown.left, shown.right);
    io::WriteStereoPngs((dir / "displayed_").string(), shown.left, shown.right, displayed_png.scale,
                        displayed_png.offset);
    io::WriteImageNpy((dir / "displayed_left.npy").string(), shown.left);
    io::WriteImageNpy((dir / "displayed_right.npy").string(), shown.right);
    displayed_files = {"displayed_left.png",
                       "displayed_right.png",
                       "displayed_side_by_side_cross.png",
                       "displayed_side_by_side_parallel.png",
                       "displayed_anaglyph.png",
                       "displayed_left.npy",
                       "displayed_right.npy"};
  }

  const render::StereoRig& rig = setup.rig;
  const render::RigParams& p = rig.params();
  nlohmann::json doc;
  doc["software"] = {{"name", "stereobs"}, {"version", STEREOBS_VERSION}};
  doc["image"] = {{"class", o.hypothesis}, {"index", o.index}};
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
  if (const object::Signal* s = model.signal()) {
    const auto c = s->Centre();
    const Extent3 e = model.extent();
    const Vec3 world{c[0] + 0.5 - static_cast<double>(e.nx) / 2,
                     c[1] + 0.5 - static_cast<double>(e.ny) / 2,
                     c[2] + 0.5 - static_cast<double>(e.nz) / 2};
    const auto pl = rig.OffAxisEye(render::Eye::kLeft).Project(world);
    const auto pr = rig.OffAxisEye(render::Eye::kRight).Project(world);
    doc["signal"] = {{"type", s->Name()},
                     {"present", key.hypothesis == object::Hypothesis::kPresent},
                     {"centre_world", {world.x, world.y, world.z}},
                     {"pixel_left", pl},
                     {"pixel_right", pr},
                     {"disparity_pixels", pr[0] - pl[0]}};
  }
  doc["render"] = {{"mode", render::CompositeModeName(setup.caster.settings().mode)},
                   {"step", setup.caster.settings().step},
                   {"termination", setup.caster.settings().termination},
                   {"transfer", setup.caster.transfer().Name()},
                   {"png_scale", scale},
                   {"seconds", seconds},
                   {"threads", threads.threads()}};
  doc["counters"] = {{"rays", counters.rays},
                     {"rays_hit", counters.rays_hit},
                     {"samples", counters.samples},
                     {"samples_saved_by_early_termination", counters.samples_saved}};
  const render::TransmittanceProfile t = render::MeasureTransmittance(
      volume, rig.Mono(), setup.caster.settings(), setup.caster.transfer());
  doc["transmittance"] = {{"depth", t.depth},
                          {"measured", t.measured},
                          {"independent_samples_model", t.independent},
                          {"per_sample", t.per_sample},
                          {"depth_1_over_e", t.depth_1_over_e},
                          {"depth_1_percent", t.depth_1_percent},
                          {"rays", t.rays}};
  doc["display"] = {{"chain", display.Describe()},
                    {"units", display.Units()},
                    {"png_scale", displayed_png.scale},
                    {"png_offset", displayed_png.offset},
                    {"png_mapping", "displayed_*.png gray = 255 png_scale (value - png_offset)"}};
  doc["files"] = {"left.png",
                  "right.png",
                  "left.npy",
                  "right.npy",
                  "side_by_side_cross.png",
                  "side_by_side_parallel.png",
                  "anaglyph.png"};
  for (const auto& f : displayed_files) doc["files"].push_back(f);
  doc["config"] = io::ConfigToJson(config);
  io::WriteJson((dir / "meta.json").string(), doc);
  out.Commit();

  std::cout << "wrote " << dir.string() << ": " << p.width << " x " << p.height
            << " per eye, delta " << rig.Delta() << " px, stereo angle "
            << Degrees(rig.StereoAngle()) << " deg; " << counters.samples << " samples ("
            << counters.samples_saved << " saved by early termination) in " << seconds
            << " s; transmittance 1/e at depth " << t.depth_1_over_e << " voxels\n";
}

}  // namespace

void AddRenderCommand(CLI::App& app) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* command =
      app.add_subcommand("render",
                         "Generate one volume and render its stereo pair (PNG, NPY, side by side, "
                         "anaglyph) with meta.json");
  o->AddTo(*command);
  command->final_callback([o] { RunRender(*o); });
}

}  // namespace stereobs::app
