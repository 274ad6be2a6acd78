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
#include "stereobs/io/render_metadata.h"
#include "stereobs/io/stereo_images.h"
#include "stereobs/object/object_config.h"
#include "stereobs/render/render_config.h"
#include "stereobs/render/transmittance.h"
#include "stereobs/render/volume_sampler.h"
#include "stereobs/study/study_config.h"

namespace stereobs::app {
namespace {

using RenderOptions = ImageOptions;

// Nothing that is not a finite number is written: an Error naming the image instead.
void RequireFinite(const Image<float>& image, const std::string& what) {
  for (int64_t n = 0; n < image.size(); ++n)
    if (!std::isfinite(image.data()[n]))
      throw Error(what + " holds a value that is not a finite number (pixel (" +
                  std::to_string(n % image.width()) + ", " + std::to_string(n / image.width()) +
                  ")): the volume's values or the display's luminance are too large to render; "
                  "lower them");
}

void RunRender(const RenderOptions& o) {
  const Config config = o.common.Load();
  ThreadLimit threads(o.common.threads);
  const object::Randomness randomness = study::ReadRandomness(config);
  const object::ObjectModel model = object::CreateObjectModel(config, randomness);
  const render::RenderSetup setup = render::CreateRenderSetup(config, model.extent());
  const display::DisplayModel display = display::CreateDisplayModel(config, randomness.seed);
  const object::ImageKey key = o.Key();
  // The volume, its padded copy, and the frames: rendered, displayed, and their PNGs.
  RequireMemory(
      model.PeakBytes() + render::WholePairBytes(setup, model.extent(), model.voxel_type()),
      "rendering one stereo pair", "lower volume.size or camera.width/height");
  io::OutputDirectory out = io::OutputDirectory::Open(o.out, o.force);
  const std::filesystem::path& dir = out.path();

  const object::Volume volume = model.Generate(key);
  render::RenderCounters counters;
  const auto start = std::chrono::steady_clock::now();
  const render::StereoPair pair = setup.caster.RenderStereo(volume, setup.rig, &counters);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  RequireFinite(pair.left, "the rendered left image");
  RequireFinite(pair.right, "the rendered right image");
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
    int64_t clamped = 0;
    const render::StereoPair shown = display.Apply(pair, key, &clamped);
    if (clamped > 0)
      std::fprintf(stderr,
                   "stereobs: warning: %lld of %lld displayed pixels had negative luminance from "
                   "the display profile's crosstalk and were clamped to 0 cd/m^2, as light is\n",
                   static_cast<long long>(clamped),
                   static_cast<long long>(shown.left.size() + shown.right.size()));
    RequireFinite(shown.left, "the displayed left image");
    RequireFinite(shown.right, "the displayed right image");
    displayed_png = display.PngScaleOf(shown);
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
  doc.update(io::RenderMetadata(setup, counters));
  if (const object::Signal* s = model.signal())
    doc["signal"] = io::SignalMetadata(*s, model.extent(), rig, key);
  doc["render"]["png_scale"] = scale;
  doc["render"]["seconds"] = seconds;
  doc["render"]["threads"] = threads.threads();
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
