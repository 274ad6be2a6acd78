// stereobs: a computational stereo observer for stereoscopic displays of 3D medical images.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.h"
#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/core/memory.h"
#include "stereobs/core/progress.h"
#include "stereobs/study/study_config.h"

namespace stereobs::app {

void CommonOptions::AddTo(CLI::App& command) {
  command.add_option("--config", config_path, "Study configuration (TOML); defaults otherwise")
      ->check(CLI::ExistingFile);
  command.add_option("--set", sets, "Override one key, e.g. --set volume.size=64 (repeatable)")
      ->take_all();
  command.add_option("--threads", threads, "Worker threads (default: all cores)")
      ->check(CLI::NonNegativeNumber);
}

Config CommonOptions::Load() const { return study::LoadConfig(config_path, sets); }

void ImageOptions::AddTo(CLI::App& command) {
  common.AddTo(command);
  command.add_option("--out", out, "Output directory")->required();
  command.add_option("--class", hypothesis, "Signal present (H1) or absent (H2)")
      ->check(CLI::IsMember({"present", "absent"}));
  command.add_option("--index", index, "Image index within its class")
      ->check(CLI::Range(int64_t{0}, int64_t{4294967295}));
}

object::ImageKey ImageOptions::Key() const {
  return {hypothesis == "present" ? object::Hypothesis::kPresent : object::Hypothesis::kAbsent,
          static_cast<uint32_t>(index)};
}

void CreateOutputDirectory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error("cannot create output directory '" + dir + "': " + ec.message());
}

}  // namespace stereobs::app

int main(int argc, char** argv) {
  stereobs::KeepFreedMemoryForReuse();
  CLI::App app{
      "stereobs: does a stereoscopic display help or hurt lesion detection? A "
      "computational observer study of 3D medical images."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("stereobs ") + STEREOBS_VERSION);
  stereobs::app::AddConfigCommand(app);
  stereobs::app::AddVolumeCommand(app);
  stereobs::app::AddRenderCommand(app);
  stereobs::app::AddRunCommand(app);
  stereobs::app::AddReportCommand(app);
  stereobs::ProgressReporter::SetEnabled(true);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const stereobs::Error& e) {
    std::fprintf(stderr, "stereobs: error: %s\n", e.what());
    return 1;
  } catch (const stereobs::InternalError& e) {
    std::fprintf(stderr, "stereobs: internal error (please report): %s\n", e.what());
    return 3;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "stereobs: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stereobs: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
