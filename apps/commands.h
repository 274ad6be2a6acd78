// The stereobs subcommands. Each registers itself on the CLI11 app with the options every
// command shares (--config, --set, --threads) and runs when chosen.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <vector>

#include "stereobs/core/config.h"

namespace stereobs::app {

struct CommonOptions {
  std::optional<std::string> config_path;
  std::vector<std::string> sets;
  int threads = 0;  // 0: all cores

  void AddTo(CLI::App& command);
  Config Load() const;
};

void AddConfigCommand(CLI::App& app);
void AddVolumeCommand(CLI::App& app);
void AddRenderCommand(CLI::App& app);
void AddRunCommand(CLI::App& app);
void AddReportCommand(CLI::App& app);

}  // namespace stereobs::app
