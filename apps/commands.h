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

  void AddTo(CLI::App& command);
  Config Load() const;
};

// The options of a command about one image: --out DIR, --class and --index.
struct ImageOptions {
  CommonOptions common;
  std::string out;
  std::string hypothesis = "present";
  int64_t index = 0;

  void AddTo(CLI::App& command);
  object::ImageKey Key() const;
};

// Creates `dir` (and its parents); an Error saying why when it cannot.
void CreateOutputDirectory(const std::string& dir);

void AddConfigCommand(CLI::App& app);
void AddVolumeCommand(CLI::App& app);
void AddRenderCommand(CLI::App& app);
void AddRunCommand(CLI::App& app);
void AddReportCommand(CLI::App& app);

}  // namespace stereobs::app
