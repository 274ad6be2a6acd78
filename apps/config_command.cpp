#include <iostream>
#include <memory>

#include "commands.h"

namespace stereobs::app {

void AddConfigCommand(CLI::App& app) {
  auto options = std::make_shared<CommonOptions>();
  CLI::App* command = app.add_subcommand(
      "config",
      "Print the full configuration as TOML: the defaults (the paper's settings), or "
      "the result of --config and --set");
  options->AddTo(*command);
  command->final_callback([options] { std::cout << options->Load().ToToml(); });
}

}  // namespace stereobs::app
