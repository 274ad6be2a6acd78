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

}  // namespace stereobs::io
