// The stereobs subcommands. Each registers itself on the CLI11 app with the options every
// command shares (--config, --set, --threads) and runs when chosen.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <vector>

#include "stereobs/core/config.h"
#include "stereobs/object/image_key.h"

namespace stereobs::app {

struct CommonOptions {
  std::optional<std::string> config_path;
  std::vector<std::string> sets;
  int threads = 0;  // 0: all cores

  // --config, --set, and --threads unless the command has no use for threads.
  void AddTo(CLI::App& command, bool with_threads = true);
  Config Load() const;
};

// The options of a command about one image: --out DIR, --class and --index.
struct ImageOptions {
  CommonOptions common;
  std::string out;
  bool force = false;
  std::string hypothesis = "present";
  int64_t index = 0;

  void AddTo(CLI::App& command);
  object::ImageKey Key() const;
};

// Exit statuses beyond 0 (success): 1 an error the user can fix, 2 a usage error, 3 an
// internal error, 4 a study that finished with failed points, 128 + N stopped by signal N.
inline constexpr int kExitUsage = 2;
inline constexpr int kExitPointsFailed = 4;

// Thrown by a command, once it has said why, to end with `status`.
struct ExitStatus {
  int status;
};

void AddConfigCommand(CLI::App& app);
void AddVolumeCommand(CLI::App& app);
void AddRenderCommand(CLI::App& app);
void AddRunCommand(CLI::App& app);
void AddReportCommand(CLI::App& app);
void AddMergeCommand(CLI::App& app);
void AddDisplayProfileCommand(CLI::App& app);
void AddPlanCommand(CLI::App& app);
void AddMrmcCommand(CLI::App& app);
void AddReaderStudyCommand(CLI::App& app);

}  // namespace stereobs::app
