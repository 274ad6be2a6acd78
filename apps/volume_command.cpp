#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.h"
#include "stereobs/core/error.h"
#include "stereobs/core/memory.h"
#include "stereobs/core/parallel.h"
#include "stereobs/core/progress.h"
#include "stereobs/io/config_json.h"
#include "stereobs/io/nifti.h"
#include "stereobs/io/npy.h"
#include "stereobs/io/output_directory.h"
#include "stereobs/object/object_config.h"
#include "stereobs/study/study_config.h"

namespace stereobs::app {
namespace {

using VolumeOptions = ImageOptions;

void RunVolume(const VolumeOptions& o) {
  const Config config = o.common.Load();
  ThreadLimit threads(o.common.threads);
  const object::ObjectModel model =
      object::CreateObjectModel(config, study::ReadRandomness(config));
  const object::ImageKey key = o.Key();
  // The volume, and the NIfTI writer's copy of it.
  RequireMemory(2 * model.PeakBytes(), "generating and writing one volume",
                "choose a smaller volume.size");

  io::OutputDirectory out = io::OutputDirectory::Open(o.out, o.force);

  const auto start = std::chrono::steady_clock::now();
  ProgressReporter progress(model.extent().nz, "volume");
  object::ObjectModel::Clipping clipping;
  const object::Volume volume = model.Generate(key, &progress, &clipping);
  progress.Done();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const object::VolumeStats stats = object::ComputeStats(volume);
  if (!std::isfinite(stats.mean) || !std::isfinite(stats.variance))
    throw Error(
        "the volume holds values that are not finite numbers: its gray levels are too "
        "large for float32 voxels; lower them");

  const std::filesystem::path& dir = out.path();
  std::visit(
      [&](const auto& grid) {
        io::WriteNifti((dir / "volume.nii.gz").string(), grid);
        io::WriteNpy((dir / "volume.npy").string(), grid);
      },
      volume);

  const Extent3 e = model.extent();
  nlohmann::json doc;
  doc["software"] = {{"name", "stereobs"}, {"version", STEREOBS_VERSION}};
  doc["image"] = {{"class", o.hypothesis}, {"index", o.index}};
  doc["shape"] = {e.nx, e.ny, e.nz};
  doc["voxel_type"] = object::VoxelTypeName(model.voxel_type());
  doc["background"] = model.background().Name();
  if (const object::Signal* s = model.signal()) {
    doc["signal"] = {{"type", s->Name()},
                     {"centre_voxel", s->Centre()},
                     {"present", key.hypothesis == object::Hypothesis::kPresent}};
  }
  doc["stats"] = {{"count", stats.count},
                  {"mean", stats.mean},
                  {"variance", stats.variance},
                  {"min", stats.min},
                  {"max", stats.max}};
  if (const std::string draw = model.background().DrawOf(key); !draw.empty())
    doc["background_draw"] = draw;
  doc["clipped_voxels"] = clipping.clipped;
  doc["clipped_fraction"] = clipping.fraction();
  doc["warnings"] = nlohmann::json::array();
  if (const std::string warning = clipping.Warning(); !warning.empty()) {
    doc["warnings"].push_back(warning);
    std::fprintf(stderr, "stereobs: warning: %s\n", warning.c_str());
  }
  doc["files"] = {{"nifti", "volume.nii.gz"}, {"npy", "volume.npy"}};
  doc["layout"] =
      "voxel (i, j, k) is NIfTI index [i, j, k] and NPY index [k, j, i]; i right, j up, k away "
      "from the viewer";
  doc["threads"] = threads.threads();
  doc["generation_seconds"] = seconds;
  doc["config"] = io::ConfigToJson(config);
  io::WriteJson((dir / "volume.json").string(), doc);
  out.Commit();

  std::cout << "wrote " << (dir / "volume.nii.gz").string() << ", volume.npy, volume.json: " << e.nx
            << " x " << e.ny << " x " << e.nz << " " << object::VoxelTypeName(model.voxel_type())
            << ", class " << o.hypothesis << ", index " << o.index << "; mean " << stats.mean
            << ", variance " << stats.variance << ", min " << stats.min << ", max " << stats.max
            << " (" << seconds << " s)\n";
}

}  // namespace

void AddVolumeCommand(CLI::App& app) {
  auto o = std::make_shared<VolumeOptions>();
  CLI::App* command = app.add_subcommand(
      "volume", "Generate one volume g and write it as NIfTI, NPY and JSON with its statistics");
  o->AddTo(*command);
  command->final_callback([o] { RunVolume(*o); });
}

}  // namespace stereobs::app
