// Configuration: a schema of every key with its type, default, valid range and meaning, and
// the values of one study merged from the defaults, a TOML file and --set overrides.
//
// Every key has a default, so an empty file is the paper's study. A key the schema does not
// know, a value of the wrong type, or one out of range is an Error that names the key, where
// the value came from (file and line, or the --set argument) and what would be valid.
//
//   Schema schema;
//   schema.Int("volume.size", 256, "Voxels along each edge of the cube").AtLeast(1);
//   Config config(schema);
//   config.MergeFile("study.toml");
//   config.Set("volume.size=64");
//   int64_t n = config.GetInt("volume.size");
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "stereobs/core/error.h"

namespace toml {
inline namespace v3 {
class node;
}
}  // namespace toml

namespace stereobs {

enum class ValueType { kBool, kInt, kFloat, kString, kIntList, kFloatList, kStringList };

using ConfigValue = std::variant<bool, int64_t, double, std::string, std::vector<int64_t>,
                                 std::vector<double>, std::vector<std::string>>;

// One configuration key: what it means and which values are valid.
struct KeySpec {
  std::string key;  // dotted: "background.lumpy.width"
  ValueType type = ValueType::kFloat;
  ConfigValue default_value;
  std::string doc;
  std::optional<double> min, max;  // for numbers and the elements of lists
  bool min_exclusive = false, max_exclusive = false;
  std::vector<std::string> choices;  // for strings and string lists; empty: any string
  std::optional<size_t> length;      // for lists: the required number of elements
  // Whether the key was given matters, not only its value (e.g. camera.stereo_angle, when
  // given, sets the eye separation, even to 0). ToToml writes such a key that was not given as
  // a comment, so that the printed configuration reads back with the same meaning.
  bool optional = false;
  // A file or directory (or glob): a relative value given in a configuration file is resolved
  // against that file's directory, as CMake and Cargo resolve theirs. kPathOrName: a value
  // without a '/' that does not end in ".toml" is a name (a shipped display profile), kept.
  enum class PathKind { kNone, kPath, kPathOrName } path = PathKind::kNone;

  KeySpec& AtLeast(double v) { return min = v, min_exclusive = false, *this; }
  KeySpec& Above(double v) { return min = v, min_exclusive = true, *this; }
  KeySpec& AtMost(double v) { return max = v, max_exclusive = false, *this; }
  KeySpec& Below(double v) { return max = v, max_exclusive = true, *this; }
  KeySpec& OneOf(std::vector<std::string> c) { return choices = std::move(c), *this; }
  KeySpec& Length(size_t n) { return length = n, *this; }
  KeySpec& Optional() { return optional = true, *this; }
  KeySpec& Path(PathKind kind = PathKind::kPath) { return path = kind, *this; }

  // "an integer at least 1", "one of \"white\", \"lumpy\"", ...
  std::string Describe() const;
};

class Schema {
 public:
  KeySpec& Bool(const std::string& key, bool def, const std::string& doc);
  KeySpec& Int(const std::string& key, int64_t def, const std::string& doc);
  KeySpec& Float(const std::string& key, double def, const std::string& doc);
  KeySpec& String(const std::string& key, const std::string& def, const std::string& doc);
  KeySpec& IntList(const std::string& key, std::vector<int64_t> def, const std::string& doc);
  KeySpec& FloatList(const std::string& key, std::vector<double> def, const std::string& doc);
  KeySpec& StringList(const std::string& key, std::vector<std::string> def, const std::string& doc);

  // A key that no longer exists: configurations giving it get an error that says what
  // replaced it ("is now background.lumpy.density, lumps per 256^3 voxels").
  void Renamed(const std::string& old_key, const std::string& replacement);
  const std::string* RenamedTo(std::string_view old_key) const;

  const KeySpec* Find(std::string_view key) const;
  // True when some key lies below this table name ("background" for "background.mean").
  bool IsTable(std::string_view prefix) const;
  const std::vector<KeySpec>& keys() const { return keys_; }
  // The closest known key by edit distance, if it is close enough to be a typo.
  std::optional<std::string> Suggest(std::string_view key) const;

 private:
  KeySpec& Add(KeySpec spec);
  std::vector<KeySpec> keys_;
  std::map<std::string, std::string, std::less<>> renamed_;
};

// The most points (combinations of swept values) a study may have.
inline constexpr int64_t kMaxSweepPoints = 10000;

// One swept field: each value makes one study (a sweep point).
struct Sweep {
  std::string key;
  std::vector<double> values;
  SourceLocation origin;
};

// The values of one sweep point: (key, value) for every sweep.
using SweepPoint = std::vector<std::pair<std::string, double>>;

class Config {
 public:
  // All keys at their defaults.
  explicit Config(const Schema& schema);

  // Merges a TOML document; later merges override earlier ones. A file's relative paths (keys
  // marked Path) are resolved against its directory, made absolute; MergeString resolves them
  // against `base_directory` when one is given, and keeps them as written otherwise.
  void MergeFile(const std::string& path);
  void MergeString(std::string_view toml, const std::string& source_name,
                   const std::string& base_directory = "");
  // One "key=value" override; value is TOML ("64", "0.5", "[1, 2]", "\"lumpy\"") or, for a
  // string key, a bare word ("lumpy").
  void Set(std::string_view assignment);

  bool GetBool(std::string_view key) const;
  int64_t GetInt(std::string_view key) const;
  double GetFloat(std::string_view key) const;
  const std::string& GetString(std::string_view key) const;
  const std::vector<int64_t>& GetIntList(std::string_view key) const;
  const std::vector<double>& GetFloatList(std::string_view key) const;
  const std::vector<std::string>& GetStringList(std::string_view key) const;

  const ConfigValue& Get(std::string_view key) const;
  const SourceLocation& OriginOf(std::string_view key) const;
  // True when the key was not given (by a file, --set or a sweep point).
  bool IsDefault(std::string_view key) const;
  const Schema& schema() const { return *schema_; }

  // Sweeps, from a [sweep] table ("display.crosstalk" = [0, 0.1] or
  // {from = 0, to = 0.2, steps = 5}) or --set sweep.display.crosstalk=[0, 0.1]. Only numeric
  // fields can be swept.
  const std::vector<Sweep>& sweeps() const { return sweeps_; }
  // Every combination of the sweeps' values, the first sweep varying slowest; one empty point
  // when there is no sweep.
  std::vector<SweepPoint> SweepPoints() const;
  // This configuration with one point's values set (and no sweeps).
  Config AtPoint(const SweepPoint& point) const;

  // An error about a valid-looking value that does not fit with the rest (e.g. a signal outside
  // the volume): names the key, its value and where it came from.
  [[noreturn]] void Fail(std::string_view key, const std::string& message) const;

  // Nothing given goes unread: a key of [table] away from its default is an Error naming it and
  // `reader` (the key that decides that [table] is not read), unless `used`. A key at its
  // default value is no matter (a printed configuration lists every key).
  void RequireUnread(std::string_view table, bool used, std::string_view reader,
                     const std::string& why) const;
  // For [prefix.NAME] tables of which the choice key `reader` selects one (background.type
  // selects [background.white], [background.file], ...): RequireUnread of every other one.
  void RequireOnlySelectedTable(std::string_view prefix, std::string_view reader) const;

  // Every key, grouped by table, each with its meaning and valid values as a comment. Parses
  // back to the same configuration.
  std::string ToToml() const;

 private:
  struct Entry {
    ConfigValue value;
    SourceLocation origin;
  };
  const Entry& EntryOf(std::string_view key, ValueType type) const;
  void Assign(const KeySpec& spec, ConfigValue value, const SourceLocation& where);

  void AddSweep(const std::string& key, const toml::node& node, const SourceLocation& where);

  const Schema* schema_;
  std::map<std::string, Entry, std::less<>> entries_;
  std::vector<Sweep> sweeps_;

  friend class ConfigMerger;
};

// A value as TOML text: 256, 0.05, "white", [0.0, 0.0].
std::string FormatConfigValue(const ConfigValue& value);

}  // namespace stereobs
