// The whole configuration of a study: every stage's keys, with the paper's settings as defaults.
//
//   Config config = LoadConfig(schema, "study.toml", {"volume.size=64"});
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "stereobs/core/config.h"
#include "stereobs/object/object_config.h"

namespace stereobs::study {

// The schema of a study, built once.
const Schema& StudySchema();

// study.seed and study.rng: what every stage that draws random numbers is given.
object::Randomness ReadRandomness(const Config& config);

// Defaults, then the file (if any), then each key=value override in order.
Config LoadConfig(const std::optional<std::string>& path, const std::vector<std::string>& sets);

}  // namespace stereobs::study
