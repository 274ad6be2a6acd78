// A configuration as JSON, nested by table: {"volume": {"size": 256, ...}, ...}.
#pragma once

#include <nlohmann/json.hpp>

#include "stereobs/core/config.h"

namespace stereobs::io {

nlohmann::json ConfigToJson(const Config& config);

// Writes `doc` to `path`, indented; an Error when the file cannot be written.
void WriteJson(const std::string& path, const nlohmann::json& doc);

// What went wrong with a JSON document, in words and without the library's own text: "it is
// not valid JSON (cut short or damaged near byte 120)", "a field has the wrong type", ...
std::string JsonErrorInWords(const nlohmann::json::exception& e);

}  // namespace stereobs::io
