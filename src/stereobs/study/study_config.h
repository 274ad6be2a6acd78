// The whole configuration of a study: every stage's keys, with the paper's settings as defaults.
//
//   Config config = LoadConfig(schema, "study.toml", {"volume.size=64"});
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "stereobs/core/config.h"

namespace stereobs::study {

// The schema of a study, built once.
const Schema& StudySchema();

// Defaults, then the file (if any), then each key=value override in order.
Config LoadConfig(const std::optional<std::string>& path, const std::vector<std::string>& sets);

}  // namespace stereobs::study
