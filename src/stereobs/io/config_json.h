// A configuration as JSON, nested by table: {"volume": {"size": 256, ...}, ...}.
#pragma once

#include <nlohmann/json.hpp>

#include "stereobs/core/config.h"

namespace stereobs::io {

nlohmann::json ConfigToJson(const Config& config);

// Writes `doc` to `path`, indented; an Error when the file cannot be written.
void WriteJson(const std::string& path, const nlohmann::json& doc);

}  // namespace stereobs::io
