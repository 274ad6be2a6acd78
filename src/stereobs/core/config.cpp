#include "stereobs/core/config.h"

#include <toml++/toml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/core/files.h"

namespace stereobs {
namespace {

const char* TypeName(ValueType t) {
  switch (t) {
    case ValueType::kBool:
      return "a boolean (true or false)";
    case ValueType::kInt:
      return "an integer";
    case ValueType::kFloat:
      return "a number";
    case ValueType::kString:
      return "a string";
    case ValueType::kIntList:
      return "a list of integers";
    case ValueType::kFloatList:
      return "a list of numbers";
    case ValueType::kStringList:
      return "a list of strings";
  }
  return "?";
}

std::string FormatDouble(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buffer[64];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, v);
  STEREOBS_CHECK(ec == std::errc());
  std::string s(buffer, end);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

std::string FormatNumber(double v) {
  if (v == std::floor(v) && std::fabs(v) < 1e15) return std::to_string(static_cast<int64_t>(v));
  return FormatDouble(v);
}

size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string TableOf(std::string_view key) {
  const size_t dot = key.rfind('.');
  return dot == std::string_view::npos ? std::string() : std::string(key.substr(0, dot));
}

std::string LeafOf(std::string_view key) {
  const size_t dot = key.rfind('.');
  return std::string(dot == std::string_view::npos ? key : key.substr(dot + 1));
}

// A TOML basic string: "..." with backslash escapes.
std::string QuoteString(const std::string& s) {
  std::string out = "\"";
  for (unsigned char ch : s) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += static_cast<char>(ch);
    } else if (ch < 0x20 || ch == 0x7f) {
      char buffer[8];
      std::snprintf(buffer, sizeof buffer, "\\u%04x", ch);
      out += buffer;
    } else {
      out += static_cast<char>(ch);
    }
  }
  return out + "\"";
}

// Valid UTF-8 (no overlong forms, no surrogates, at most U+10FFFF).
bool IsUtf8(std::string_view s) {
  size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    size_t n = 0;
    uint32_t cp = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xe0) == 0xc0) {
      n = 1, cp = c & 0x1f;
    } else if ((c & 0xf0) == 0xe0) {
      n = 2, cp = c & 0x0f;
    } else if ((c & 0xf8) == 0xf0) {
      n = 3, cp = c & 0x07;
    } else {
      return false;
    }
    for (size_t k = 1; k <= n; ++k) {
      if (i + k >= s.size()) return false;
      const unsigned char d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xc0) != 0x80) return false;
      cp = (cp << 6) | (d & 0x3f);
    }
    const uint32_t min[] = {0, 0x80, 0x800, 0x10000};
    if (cp < min[n] || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return false;
    i += n + 1;
  }
  return true;
}

// The deepest nesting of arrays and inline tables, and the most parts of any key, in a TOML
// text, outside strings and comments: checked before the parser recurses into it.
void CheckNesting(std::string_view text, const std::string& source) {
  constexpr int kMaxDepth = 32, kMaxKeyParts = 32;
  int depth = 0, line = 1, dots = 0;
  bool in_key = true;  // before the line's '=' (or in a [table] header)
  for (size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (ch == '\n') {
      ++line, dots = 0, in_key = depth == 0;
      continue;
    }
    if (ch == '#') {
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
      continue;
    }
    if (ch == '"' || ch == '\'') {
      const bool triple = text.substr(i, 3) == std::string(3, ch);
      const std::string close = triple ? std::string(3, ch) : std::string(1, ch);
      size_t j = i + close.size();
      while (j < text.size() && text.substr(j, close.size()) != close) {
        if (text[j] == '\n') ++line;
        if (ch == '"' && text[j] == '\\') ++j;
        ++j;
      }
      i = std::min(text.size(), j + close.size()) - 1;
      continue;
    }
    if (ch == '=') in_key = false;
    if (ch == '.' && in_key && ++dots >= kMaxKeyParts)
      throw Error(SourceLocation{source, line},
                  "a key of more than " + std::to_string(kMaxKeyParts) + " parts");
    if (ch == '[' || ch == '{') {
      if (++depth > kMaxDepth)
        throw Error(SourceLocation{source, line},
                    "arrays or tables nested more than " + std::to_string(kMaxDepth) + " deep");
      if (ch == '{') in_key = true;
    }
    if (ch == ']' || ch == '}') depth = std::max(0, depth - 1);
    if (ch == ',' && depth > 0) in_key = true, dots = 0;
  }
}

}  // namespace

std::string FormatConfigValue(const ConfigValue& value) {
  struct Visitor {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(int64_t i) const { return std::to_string(i); }
    std::string operator()(double d) const { return FormatDouble(d); }
    std::string operator()(const std::string& s) const { return QuoteString(s); }
    std::string operator()(const std::vector<int64_t>& v) const {
      std::string s = "[";
      for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
      return s + "]";
    }
    std::string operator()(const std::vector<double>& v) const {
      std::string s = "[";
      for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + FormatDouble(v[i]);
      return s + "]";
    }
    std::string operator()(const std::vector<std::string>& v) const {
      std::string s = "[";
      for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + QuoteString(v[i]);
      return s + "]";
    }
  };
  return std::visit(Visitor{}, value);
}

std::string KeySpec::Describe() const {
  std::string s = TypeName(type);
  if (length) s += " of length " + std::to_string(*length);
  if (!choices.empty() && type == ValueType::kStringList) {
    s += ", each one of";
    for (size_t i = 0; i < choices.size(); ++i) s += (i ? ", \"" : " \"") + choices[i] + "\"";
    return s;
  }
  if (!choices.empty()) {
    s = "one of";
    for (size_t i = 0; i < choices.size(); ++i) s += (i ? ", \"" : " \"") + choices[i] + "\"";
    return s;
  }
  const bool list = type == ValueType::kIntList || type == ValueType::kFloatList;
  const std::string each = list ? ", each" : "";
  if (min && max) {
    s += each + " in " + std::string(min_exclusive ? "(" : "[") + FormatNumber(*min) + ", " +
         FormatNumber(*max) + (max_exclusive ? ")" : "]");
  } else if (min) {
    s += each + (min_exclusive ? " above " : " at least ") + FormatNumber(*min);
  } else if (max) {
    s += each + (max_exclusive ? " below " : " at most ") + FormatNumber(*max);
  }
  return s;
}

namespace {
KeySpec MakeSpec(const std::string& key, ValueType type, ConfigValue def, const std::string& doc) {
  KeySpec spec;
  spec.key = key;
  spec.type = type;
  spec.default_value = std::move(def);
  spec.doc = doc;
  return spec;
}
}  // namespace

KeySpec& Schema::Add(KeySpec spec) {
  STEREOBS_CHECK(Find(spec.key) == nullptr);
  keys_.push_back(std::move(spec));
  return keys_.back();
}

KeySpec& Schema::Bool(const std::string& key, bool def, const std::string& doc) {
  return Add(MakeSpec(key, ValueType::kBool, def, doc));
}
KeySpec& Schema::Int(const std::string& key, int64_t def, const std::string& doc) {
  return Add(MakeSpec(key, ValueType::kInt, def, doc));
}
KeySpec& Schema::Float(const std::string& key, double def, const std::string& doc) {
  return Add(MakeSpec(key, ValueType::kFloat, def, doc));
}
KeySpec& Schema::String(const std::string& key, const std::string& def, const std::string& doc) {
  return Add(MakeSpec(key, ValueType::kString, def, doc));
}
KeySpec& Schema::IntList(const std::string& key, std::vector<int64_t> def, const std::string& doc) {
  return Add(MakeSpec(key, ValueType::kIntList, std::move(def), doc));
}
KeySpec& Schema::FloatList(const std::string& key, std::vector<double> def,
                           const std::string& doc) {
  return Add(MakeSpec(key, ValueType::kFloatList, std::move(def), doc));
}
KeySpec& Schema::StringList(const std::string& key, std::vector<std::string> def,
                            const std::string& doc) {
  return Add(MakeSpec(key, ValueType::kStringList, std::move(def), doc));
}

void Schema::Renamed(const std::string& old_key, const std::string& replacement) {
  renamed_[old_key] = replacement;
}

const std::string* Schema::RenamedTo(std::string_view old_key) const {
  const auto it = renamed_.find(old_key);
  return it == renamed_.end() ? nullptr : &it->second;
}

const KeySpec* Schema::Find(std::string_view key) const {
  for (const KeySpec& spec : keys_)
    if (spec.key == key) return &spec;
  return nullptr;
}

bool Schema::IsTable(std::string_view prefix) const {
  for (const KeySpec& spec : keys_)
    if (spec.key.size() > prefix.size() && spec.key.compare(0, prefix.size(), prefix) == 0 &&
        spec.key[prefix.size()] == '.')
      return true;
  return false;
}

std::optional<std::string> Schema::Suggest(std::string_view key) const {
  const KeySpec* best = nullptr;
  size_t best_distance = 0;
  for (const KeySpec& spec : keys_) {
    const size_t d = std::min(EditDistance(key, spec.key), EditDistance(LeafOf(key), spec.key));
    if (!best || d < best_distance) best = &spec, best_distance = d;
  }
  if (best && best_distance <= std::max<size_t>(2, key.size() / 4)) return best->key;
  return std::nullopt;
}

// Reads TOML nodes into typed values, checking each against its KeySpec.
class ConfigMerger {
 public:
  ConfigMerger(Config& config, std::string source, std::string base_directory)
      : config_(config), source_(std::move(source)), base_(std::move(base_directory)) {}

  void MergeTable(const toml::table& table, const std::string& prefix) {
    for (auto&& [k, node] : table) {
      const std::string key =
          prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
      const SourceLocation where = At(node);
      const Schema& schema = config_.schema();
      if (prefix.empty() && key == "sweep") {
        if (!node.is_table()) throw Error(where, "[sweep] must be a table of \"key\" = [values]");
        MergeSweeps(*node.as_table(), "");
        continue;
      }
      if (const KeySpec* spec = schema.Find(key)) {
        config_.Assign(*spec, Resolve(*spec, Convert(*spec, node, where)), where);
      } else if (schema.IsTable(key)) {
        if (!node.is_table())
          throw Error(where,
                      "'" + key + "' is a table of settings ([" + key + "]), not a single value");
        MergeTable(*node.as_table(), key);
      } else if (node.is_table()) {
        throw Error(where, UnknownTableMessage(key));
      } else {
        throw Error(where, UnknownKeyMessage(key));
      }
    }
  }

  // [sweep] entries: quoted dotted keys, or nested tables that spell the same key.
  void MergeSweeps(const toml::table& table, const std::string& prefix) {
    for (auto&& [k, node] : table) {
      const std::string key =
          prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
      if (node.is_table() && !config_.schema().Find(key)) {
        MergeSweeps(*node.as_table(), key);
        continue;
      }
      config_.AddSweep(key, node, At(node));
    }
  }

  ConfigValue Convert(const KeySpec& spec, const toml::node& node, const SourceLocation& where) {
    auto wrong_type = [&]() -> Error {
      return Error(where, spec.key + " must be " + spec.Describe() + ", got " + Show(node));
    };
    switch (spec.type) {
      case ValueType::kBool:
        if (!node.is_boolean()) throw wrong_type();
        return *node.value<bool>();
      case ValueType::kInt: {
        if (!node.is_integer()) throw wrong_type();
        const int64_t v = *node.value<int64_t>();
        CheckRange(spec, static_cast<double>(v), where);
        return v;
      }
      case ValueType::kFloat: {
        if (!node.is_number()) throw wrong_type();
        // An integer beyond 2^53 has no exact double: it would silently become another number.
        if (node.is_integer()) {
          const int64_t i = *node.value<int64_t>();
          if (i > (int64_t{1} << 53) || i < -(int64_t{1} << 53))
            throw Error(where, spec.key + " = " + std::to_string(i) +
                                   " cannot be held exactly as a number (beyond 2^53); " +
                                   spec.key + " must be " + spec.Describe());
        }
        const double v = *node.value<double>();
        CheckRange(spec, v, where);
        return v;
      }
      case ValueType::kString: {
        if (!node.is_string()) throw wrong_type();
        std::string v = *node.value<std::string>();
        CheckChoice(spec, v, where);
        return v;
      }
      case ValueType::kStringList: {
        const toml::array* array = node.as_array();
        if (!array) throw wrong_type();
        std::vector<std::string> strings;
        for (const toml::node& element : *array) {
          if (!element.is_string()) throw wrong_type();
          strings.push_back(*element.value<std::string>());
          CheckChoice(spec, strings.back(), where);
        }
        return strings;
      }
      case ValueType::kIntList:
      case ValueType::kFloatList: {
        const toml::array* array = node.as_array();
        if (!array) throw wrong_type();
        if (spec.length && array->size() != *spec.length)
          throw Error(where, spec.key + " must be " + spec.Describe() + ", got " +
                                 std::to_string(array->size()) + " elements");
        std::vector<int64_t> ints;
        std::vector<double> doubles;
        for (const toml::node& element : *array) {
          const bool ok =
              spec.type == ValueType::kIntList ? element.is_integer() : element.is_number();
          if (!ok) throw wrong_type();
          const double v = *element.value<double>();
          CheckRange(spec, v, where);
          if (spec.type == ValueType::kIntList)
            ints.push_back(*element.value<int64_t>());
          else
            doubles.push_back(v);
        }
        if (spec.type == ValueType::kIntList) return ints;
        return doubles;
      }
    }
    throw wrong_type();
  }

  // A relative path, resolved against the file's directory.
  ConfigValue Resolve(const KeySpec& spec, ConfigValue value) const {
    if (spec.path == KeySpec::PathKind::kNone || base_.empty()) return value;
    auto* text = std::get_if<std::string>(&value);
    if (!text || text->empty() || (*text)[0] == '/') return value;
    if (spec.path == KeySpec::PathKind::kPathOrName && text->find('/') == std::string::npos &&
        std::filesystem::path(*text).extension() != ".toml")
      return value;
    return (std::filesystem::path(base_) / *text).lexically_normal().string();
  }

  std::string UnknownKeyMessage(const std::string& key) const {
    const Schema& schema = config_.schema();
    if (const std::string* replacement = schema.RenamedTo(key))
      return "'" + key + "' is no longer a key: " + *replacement;
    std::string message = "unknown key '" + key + "'";
    if (auto suggestion = schema.Suggest(key)) message += "; did you mean '" + *suggestion + "'?";
    const std::string table = TableOf(key);
    std::vector<std::string> siblings;
    for (const KeySpec& spec : schema.keys()) {
      if (TableOf(spec.key) == table) siblings.push_back(LeafOf(spec.key));
    }
    if (!siblings.empty()) {
      message +=
          " Keys in " + (table.empty() ? std::string("the top level") : "[" + table + "]") + ":";
      for (size_t i = 0; i < siblings.size(); ++i) message += (i ? ", " : " ") + siblings[i];
    } else {
      message += " (run 'stereobs config' to list every key)";
    }
    return message;
  }

  std::string UnknownTableMessage(const std::string& table) const {
    const Schema& schema = config_.schema();
    const std::string parent = TableOf(table);
    std::vector<std::string> siblings;  // the tables beside this one
    for (const KeySpec& spec : schema.keys()) {
      std::string t = TableOf(spec.key);
      while (!t.empty() && TableOf(t) != parent) t = TableOf(t);
      if (!t.empty() && std::find(siblings.begin(), siblings.end(), t) == siblings.end())
        siblings.push_back(t);
    }
    std::sort(siblings.begin(), siblings.end());
    std::string message = "unknown table [" + table + "]";
    std::string best;
    size_t best_distance = 0;
    for (const std::string& s : siblings) {
      const size_t d = EditDistance(table, s);
      if (best.empty() || d < best_distance) best = s, best_distance = d;
    }
    if (!best.empty() && best_distance <= std::max<size_t>(2, table.size() / 4))
      message += "; did you mean [" + best + "]?";
    if (!siblings.empty()) {
      message += " Tables:";
      for (size_t i = 0; i < siblings.size(); ++i)
        message += (i ? ", " : " ") + LeafOf(siblings[i]);
    }
    return message;
  }

  SourceLocation At(const toml::node& node) const {
    return {source_, static_cast<int>(node.source().begin.line)};
  }

 private:
  static std::string Show(const toml::node& node) {
    if (node.is_table()) return "a table";
    if (node.is_string()) return "the string " + QuoteString(*node.value<std::string>());
    std::ostringstream os;
    if (node.is_array()) os << "a list ";
    node.visit([&](auto&& v) {
      if constexpr (!toml::is_table<decltype(v)>) os << v;
    });
    return os.str();
  }

  static void CheckRange(const KeySpec& spec, double v, const SourceLocation& where) {
    const bool list = spec.type == ValueType::kIntList || spec.type == ValueType::kFloatList;
    if (std::isnan(v) || std::isinf(v))
      throw Error(where, spec.key + " must be a finite number (" + spec.Describe() + "), got " +
                             FormatDouble(v));
    const bool below = spec.min && (spec.min_exclusive ? v <= *spec.min : v < *spec.min);
    const bool above = spec.max && (spec.max_exclusive ? v >= *spec.max : v > *spec.max);
    if (below || above)
      throw Error(where, spec.key + (list ? " elements" : "") + " must be " + spec.Describe() +
                             ", got " + FormatNumber(v));
  }

  static void CheckChoice(const KeySpec& spec, const std::string& v, const SourceLocation& where) {
    if (spec.choices.empty() ||
        std::find(spec.choices.begin(), spec.choices.end(), v) != spec.choices.end())
      return;
    throw Error(where, spec.key + " must be " + spec.Describe() + ", got " + QuoteString(v));
  }

  Config& config_;
  std::string source_;
  std::string base_;  // what relative paths are resolved against; empty: kept as written
};

Config::Config(const Schema& schema) : schema_(&schema) {
  for (const KeySpec& spec : schema.keys())
    entries_[spec.key] = Entry{spec.default_value, SourceLocation{"default", 0}};
}

void Config::MergeFile(const std::string& path) {
  std::error_code ec;
  std::filesystem::path dir = std::filesystem::absolute(std::filesystem::path(path), ec);
  if (ec) dir = std::filesystem::path(path);
  MergeString(ReadRegularFile(path, "configuration file", kMaxTextFileBytes), path,
              dir.parent_path().string());
}

void Config::MergeString(std::string_view text, const std::string& source_name,
                         const std::string& base_directory) {
  CheckNesting(text, source_name);
  toml::table table;
  try {
    table = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    throw Error(SourceLocation{source_name, static_cast<int>(e.source().begin.line)},
                "invalid TOML: " + std::string(e.description()));
  }
  ConfigMerger(*this, source_name, base_directory).MergeTable(table, "");
}

void Config::Set(std::string_view assignment) {
  for (char ch : assignment)
    if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f)
      throw Error("--set: a control character (newline, tab, ...) in " +
                  QuoteString(std::string(assignment)) +
                  "; give each override as one line, key=value");
  if (!IsUtf8(assignment))
    throw Error("--set: " + QuoteString(std::string(assignment)) + " is not valid UTF-8");
  const SourceLocation where{"--set " + std::string(assignment), 0};
  const size_t eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0)
    throw Error(where, "expected key=value, for example --set volume.size=64");
  std::string key(assignment.substr(0, eq));
  key.erase(key.find_last_not_of(" \t") + 1);
  std::string text(assignment.substr(eq + 1));
  if (key.rfind("sweep.", 0) == 0) {
    toml::table parsed;
    try {
      parsed = toml::parse("v = " + text);
    } catch (const toml::parse_error&) {
      throw Error(where,
                  "a sweep needs a list of numbers, e.g. --set sweep.display.crosstalk=[0, 0.1]");
    }
    AddSweep(key.substr(6), *parsed.get("v"), where);
    return;
  }
  const KeySpec* spec = schema_->Find(key);
  ConfigMerger merger(*this, where.source, "");
  if (!spec) throw Error(where, merger.UnknownKeyMessage(key));
  toml::table parsed;
  bool ok = true;
  try {
    parsed = toml::parse("v = " + text);
  } catch (const toml::parse_error&) {
    ok = false;
  }
  if (!ok || !parsed.contains("v")) {
    if (spec->type != ValueType::kString)
      throw Error(where, key + " must be " + spec->Describe() + ", got '" + text + "'");
    parsed.insert_or_assign("v", text);  // a bare word for a string key
  }
  Assign(*spec, merger.Convert(*spec, *parsed.get("v"), where), where);
}

void Config::AddSweep(const std::string& key, const toml::node& node, const SourceLocation& where) {
  const KeySpec* spec = schema_->Find(key);
  if (!spec)
    throw Error(where, "sweep over an unknown key: " +
                           ConfigMerger(*this, where.source, "").UnknownKeyMessage(key));
  if (spec->type != ValueType::kInt && spec->type != ValueType::kFloat)
    throw Error(where, "cannot sweep " + key + ": only numeric fields can be swept, it is " +
                           spec->Describe());
  std::vector<double> values;
  if (const toml::array* array = node.as_array()) {
    for (const toml::node& element : *array) {
      if (!element.is_number()) throw Error(where, "sweep " + key + " must be a list of numbers");
      values.push_back(*element.value<double>());
    }
  } else if (const toml::table* range = node.as_table()) {
    const auto from = (*range)["from"].value<double>(), to = (*range)["to"].value<double>();
    const auto steps = (*range)["steps"].value<int64_t>();
    if (!from || !to || !steps || *steps < 2 || range->size() != 3)
      throw Error(where, "sweep " + key + " as a range is {from = a, to = b, steps = n}, n >= 2");
    if (*steps > kMaxSweepPoints)
      throw Error(where, "sweep " + key + " has " + std::to_string(*steps) +
                             " steps; a study has at most " + std::to_string(kMaxSweepPoints) +
                             " sweep points");
    for (int64_t i = 0; i < *steps; ++i)
      values.push_back(*from +
                       (*to - *from) * static_cast<double>(i) / static_cast<double>(*steps - 1));
  } else {
    throw Error(where, "sweep " + key + " must be a list of numbers or {from, to, steps}");
  }
  if (values.empty()) throw Error(where, "sweep " + key + " has no values");
  if (values.size() > static_cast<size_t>(kMaxSweepPoints))
    throw Error(where, "sweep " + key + " has " + std::to_string(values.size()) +
                           " values; a study has at most " + std::to_string(kMaxSweepPoints) +
                           " sweep points");
  for (double v : values) {
    // Each value must be valid for its key, as if set alone.
    toml::table t;
    if (spec->type == ValueType::kInt) {
      if (std::fabs(v) > 9007199254740992.0)
        throw Error(where, "sweep " + key + ": " + FormatDouble(v) +
                               " is beyond 2^53, where integers are not exact");
      if (v != std::floor(v))
        throw Error(where,
                    "sweep " + key + ": " + key + " must be an integer, got " + FormatDouble(v));
      t.insert_or_assign("v", static_cast<int64_t>(v));
    } else {
      t.insert_or_assign("v", v);
    }
    ConfigMerger(*this, where.source, "").Convert(*spec, *t.get("v"), where);
  }
  bool replaced = false;
  for (Sweep& s : sweeps_)
    if (s.key == key) s = {key, values, where}, replaced = true;
  if (!replaced) sweeps_.push_back({key, std::move(values), where});
  double points = 1;
  for (const Sweep& s : sweeps_) points *= static_cast<double>(s.values.size());
  if (points > kMaxSweepPoints)
    throw Error(where, "the sweeps make " + FormatNumber(points) +
                           " points (every combination of their values); a study has at most " +
                           std::to_string(kMaxSweepPoints));
}

std::vector<SweepPoint> Config::SweepPoints() const {
  std::vector<SweepPoint> points{{}};
  for (const Sweep& s : sweeps_) {
    std::vector<SweepPoint> next;
    for (const SweepPoint& p : points)
      for (double v : s.values) {
        SweepPoint q = p;
        q.emplace_back(s.key, v);
        next.push_back(std::move(q));
      }
    points = std::move(next);
  }
  return points;
}

Config Config::AtPoint(const SweepPoint& point) const {
  Config c = *this;
  c.sweeps_.clear();
  for (const auto& [key, value] : point) {
    const KeySpec* spec = schema_->Find(key);
    STEREOBS_CHECK(spec != nullptr);
    SourceLocation where{"sweep", 0};
    for (const Sweep& s : sweeps_)
      if (s.key == key) where = s.origin;
    if (spec->type == ValueType::kInt)
      c.Assign(*spec, static_cast<int64_t>(value), where);
    else
      c.Assign(*spec, value, where);
  }
  return c;
}

void Config::Assign(const KeySpec& spec, ConfigValue value, const SourceLocation& where) {
  auto check_text = [&](const std::string& text) {
    if (!IsUtf8(text)) throw Error(where, spec.key + " is not valid UTF-8");
    for (char ch : text)
      if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f)
        throw Error(where, spec.key + " holds a control character (newline, tab, ...): " +
                               QuoteString(text));
  };
  if (const auto* text = std::get_if<std::string>(&value)) check_text(*text);
  if (const auto* list = std::get_if<std::vector<std::string>>(&value))
    for (const std::string& text : *list) check_text(text);
  if (spec.type == ValueType::kFloat && std::holds_alternative<int64_t>(value))
    value = static_cast<double>(std::get<int64_t>(value));
  entries_[spec.key] = Entry{std::move(value), where};
}

const Config::Entry& Config::EntryOf(std::string_view key, ValueType type) const {
  const KeySpec* spec = schema_->Find(key);
  if (!spec) CheckFailed(__FILE__, __LINE__, "no configuration key '" + std::string(key) + "'");
  if (spec->type != type)
    CheckFailed(__FILE__, __LINE__,
                "configuration key '" + std::string(key) + "' is not " + TypeName(type));
  return entries_.find(key)->second;
}

bool Config::GetBool(std::string_view key) const {
  return std::get<bool>(EntryOf(key, ValueType::kBool).value);
}
int64_t Config::GetInt(std::string_view key) const {
  return std::get<int64_t>(EntryOf(key, ValueType::kInt).value);
}
double Config::GetFloat(std::string_view key) const {
  return std::get<double>(EntryOf(key, ValueType::kFloat).value);
}
const std::string& Config::GetString(std::string_view key) const {
  return std::get<std::string>(EntryOf(key, ValueType::kString).value);
}
const std::vector<int64_t>& Config::GetIntList(std::string_view key) const {
  return std::get<std::vector<int64_t>>(EntryOf(key, ValueType::kIntList).value);
}
const std::vector<double>& Config::GetFloatList(std::string_view key) const {
  return std::get<std::vector<double>>(EntryOf(key, ValueType::kFloatList).value);
}
const std::vector<std::string>& Config::GetStringList(std::string_view key) const {
  return std::get<std::vector<std::string>>(EntryOf(key, ValueType::kStringList).value);
}

const ConfigValue& Config::Get(std::string_view key) const {
  const auto it = entries_.find(key);
  if (it == entries_.end())
    CheckFailed(__FILE__, __LINE__, "no configuration key '" + std::string(key) + "'");
  return it->second.value;
}

const SourceLocation& Config::OriginOf(std::string_view key) const {
  const auto it = entries_.find(key);
  if (it == entries_.end())
    CheckFailed(__FILE__, __LINE__, "no configuration key '" + std::string(key) + "'");
  return it->second.origin;
}

bool Config::IsDefault(std::string_view key) const {
  const SourceLocation& origin = OriginOf(key);
  return origin.source == "default" && origin.line == 0;
}

void Config::Fail(std::string_view key, const std::string& message) const {
  const SourceLocation& origin = OriginOf(key);
  const std::string value = std::string(key) + " = " + FormatConfigValue(Get(key));
  if (IsDefault(key)) throw Error(value + " (the default): " + message);
  throw Error(origin, value + ": " + message);
}

void Config::RequireUnread(std::string_view table, bool used, std::string_view reader,
                           const std::string& why) const {
  if (used) return;
  const std::string prefix = std::string(table) + ".";
  for (const KeySpec& spec : schema_->keys()) {
    if (spec.key.rfind(prefix, 0) != 0 || Get(spec.key) == spec.default_value) continue;
    const std::string by =
        std::string(reader) + " = " + FormatConfigValue(Get(reader)) + " (" +
        (IsDefault(reader) ? std::string("the default") : OriginOf(reader).ToString()) + ")";
    Fail(spec.key, "nothing reads it: " + by + " " + why + "; change " + std::string(reader) +
                       ", or remove " + spec.key);
  }
}

void Config::RequireOnlySelectedTable(std::string_view prefix, std::string_view reader) const {
  const std::string& chosen = GetString(reader);
  std::vector<std::string> tables;
  const std::string start = std::string(prefix) + ".";
  for (const KeySpec& spec : schema_->keys()) {
    if (spec.key.rfind(start, 0) != 0) continue;
    const size_t dot = spec.key.find('.', start.size());
    if (dot == std::string::npos) continue;  // a key of [prefix] itself
    const std::string name = spec.key.substr(start.size(), dot - start.size());
    if (std::find(tables.begin(), tables.end(), name) == tables.end()) tables.push_back(name);
  }
  for (const std::string& name : tables)
    RequireUnread(start + name, name == chosen, reader,
                  "reads [" + start + chosen + "], not [" + start + name + "]");
}

std::string Config::ToToml() const {
  std::vector<std::string> tables;
  for (const KeySpec& spec : schema_->keys()) {
    const std::string t = TableOf(spec.key);
    if (std::find(tables.begin(), tables.end(), t) == tables.end()) tables.push_back(t);
  }
  std::ostringstream out;
  bool first = true;
  for (const std::string& table : tables) {
    if (!first) out << "\n";
    first = false;
    if (!table.empty()) out << "[" << table << "]\n";
    for (const KeySpec& spec : schema_->keys()) {
      if (TableOf(spec.key) != table) continue;
      out << "# " << spec.doc << " (" << spec.Describe() << ")\n";
      if (spec.optional && IsDefault(spec.key)) out << "# (not given) ";
      out << LeafOf(spec.key) << " = " << FormatConfigValue(Get(spec.key)) << "\n";
    }
  }
  if (!sweeps_.empty()) {
    out << "\n# Each combination of these values is one study.\n[sweep]\n";
    for (const Sweep& s : sweeps_)
      out << QuoteString(s.key) << " = " << FormatConfigValue(s.values) << "\n";
  }
  return out.str();
}

}  // namespace stereobs
