// stereobs: a computational stereo observer for stereoscopic displays of 3D medical images.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "commands.h"
#include "mpi_session.h"
#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/core/memory.h"
#include "stereobs/core/progress.h"
#include "stereobs/study/communicator.h"
#include "stereobs/study/study_config.h"

namespace stereobs::app {

void CommonOptions::AddTo(CLI::App& command, bool with_threads) {
  command.add_option("--config", config_path, "Study configuration (TOML); defaults otherwise")
      ->check(CLI::ExistingFile);
  command.add_option("--set", sets, "Override one key, e.g. --set volume.size=64 (repeatable)")
      ->take_all();
  if (with_threads)
    command.add_option("--threads", threads, "Worker threads (default: all cores)")
        ->check(CLI::NonNegativeNumber);
}

Config CommonOptions::Load() const { return study::LoadConfig(config_path, sets); }

void ImageOptions::AddTo(CLI::App& command) {
  common.AddTo(command);
  command.add_option("--out", out, "Output directory")->required();
  command.add_flag("--force", force,
                   "Replace what an earlier command wrote in --out (kept until the new files are "
                   "complete)");
  command.add_option("--class", hypothesis, "Signal present (H1) or absent (H2)")
      ->check(CLI::IsMember({"present", "absent"}));
  command.add_option("--index", index, "Image index within its class")
      ->check(CLI::Range(int64_t{0}, int64_t{4294967295}));
}

object::ImageKey ImageOptions::Key() const {
  return {hypothesis == "present" ? object::Hypothesis::kPresent : object::Hypothesis::kAbsent,
          static_cast<uint32_t>(index)};
}

}  // namespace stereobs::app

namespace {

constexpr const char* kUsage =
    "usage: stereobs "
    "{config|volume|render|run|merge|report|plan|display-profile|mrmc|reader-study} [options]; "
    "'stereobs --help' or 'stereobs COMMAND --help' for more";

}  // namespace

int main(int argc, char** argv) {
  using stereobs::app::kExitUsage;
  stereobs::KeepFreedMemoryForReuse();
  std::unique_ptr<stereobs::app::MpiSession> mpi;
  try {
    mpi = stereobs::app::MpiSession::StartIfLaunched(&argc, &argv);
  } catch (const stereobs::Error& e) {
    std::fprintf(stderr, "stereobs: error: %s\n", e.what());
    return 1;
  }
  const int rank = mpi ? mpi->comm().rank() : 0;
  const bool several = mpi && mpi->comm().size() > 1;
  const std::string who = several ? "stereobs: rank " + std::to_string(rank) : "stereobs";
  // An error this rank alone saw: the others may wait on it in an exchange, so the whole job
  // ends at once.
  auto alone = [&](int status) {
    if (several) mpi->Abort(status);
    return status;
  };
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
  stereobs::app::AddMergeCommand(app);
  stereobs::app::AddDisplayProfileCommand(app);
  stereobs::app::AddPlanCommand(app);
  stereobs::app::AddMrmcCommand(app);
  stereobs::app::AddReaderStudyCommand(app);
  stereobs::ProgressReporter::SetEnabled(rank == 0);
  if (argc >= 2 && argv[1][0] != '-') {
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands({})) known = known || sub->get_name() == argv[1];
    if (!known) {
      std::fprintf(stderr, "stereobs: unknown command '%s'\n%s\n", argv[1], kUsage);
      return kExitUsage;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "stereobs: %s\n%s\n", e.what(), kUsage);
    return kExitUsage;
  } catch (const stereobs::app::ExitStatus& e) {
    return e.status;
  } catch (const stereobs::study::CollectiveError& e) {
    // Every rank has it: rank 0 says it.
    if (rank == 0) std::fprintf(stderr, "stereobs: error: %s\n", e.what());
    return 1;
  } catch (const stereobs::Error& e) {
    std::fprintf(stderr, "%s: error: %s\n", who.c_str(), e.what());
    return alone(1);
  } catch (const stereobs::InternalError& e) {
    std::fprintf(stderr, "%s: internal error (please report): %s\n", who.c_str(), e.what());
    return alone(3);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "%s: error: out of memory\n", who.c_str());
    return alone(1);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", who.c_str(), e.what());
    return alone(1);
  }
  return 0;
}
