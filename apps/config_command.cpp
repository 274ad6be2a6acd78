#include <iostream>
#include <memory>

#include "commands.h"
#include "stereobs/core/error.h"
#include "stereobs/study/pipeline.h"

namespace stereobs::app {

void AddConfigCommand(CLI::App& app) {
  auto options = std::make_shared<CommonOptions>();
  CLI::App* command = app.add_subcommand(
      "config",
      "Print the full configuration as TOML: the defaults (the paper's settings), or "
      "the result of --config and --set");
  options->AddTo(*command, /*with_threads=*/false);
  command->final_callback([options] {
    const Config config = options->Load();
    study::CheckConfig(config);
    std::cout << config.ToToml() << std::flush;
    if (!std::cout) throw Error("cannot write the configuration to standard output");
  });
}

}  // namespace stereobs::app
