#include "stereobs/io/config_json.h"

#include "stereobs/io/atomic_file.h"

namespace stereobs::io {

nlohmann::json ConfigToJson(const Config& config) {
  nlohmann::json root = nlohmann::json::object();
  for (const KeySpec& spec : config.schema().keys()) {
    std::string path;
    path.reserve(spec.key.size() + 1);
    path.push_back('/');
    for (char ch : spec.key) path.push_back(ch == '.' ? '/' : ch);
    const nlohmann::json::json_pointer pointer(path);
    std::visit([&](const auto& v) { root[pointer] = v; }, config.Get(spec.key));
  }
  return root;
}

void WriteJson(const std::string& path, const nlohmann::json& doc) {
  WriteTextFile(path, doc.dump(2) + "\n");
}

std::string JsonErrorInWords(const nlohmann::json::exception& e) {
  if (const auto* parse = dynamic_cast<const nlohmann::json::parse_error*>(&e)) {
    if (parse->byte <= 1) return "it is empty or not JSON";
    return "it is not valid JSON (cut short or damaged near byte " + std::to_string(parse->byte) +
           ")";
  }
  if (dynamic_cast<const nlohmann::json::type_error*>(&e))
    return "a field has the wrong type (a number where a list or a table belongs, say)";
  if (dynamic_cast<const nlohmann::json::out_of_range*>(&e)) return "a field it needs is missing";
  return "it does not hold what stereobs writes there";
}

}  // namespace stereobs::io
