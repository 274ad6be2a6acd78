#include "stereobs/display/profile.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/core/files.h"

namespace stereobs::display {
namespace {

// The brightest luminance a profile may give, cd/m^2: far beyond any display (HDR monitors reach
// a few thousand), and small enough that the display chain stays finite.
constexpr double kMaxLuminance = 1e6;

namespace fs = std::filesystem;

// Reads one profile's tables, each value checked where it stands.
class ProfileReader {
 public:
  ProfileReader(const toml::table& root, std::string source)
      : root_(root), source_(std::move(source)) {}

  // The node at a dotted key, or null; every key read is remembered for Unknown().
  const toml::node* Find(const std::string& key) {
    read_.insert(key);
    const toml::node* node = root_.at_path(key).node();
    return node;
  }

  [[noreturn]] void Fail(const std::string& key, const std::string& message) const {
    const toml::node* node = root_.at_path(key).node();
    const int line = node ? static_cast<int>(node->source().begin.line) : 0;
    throw Error(SourceLocation{source_, line}, "display profile: " + key + " " + message);
  }

  double Number(const std::string& key, const toml::node& node) const {
    if (!node.is_number()) Fail(key, "must be a number");
    const double v = *node.value<double>();
    if (!std::isfinite(v)) Fail(key, "must be a finite number, not " + std::to_string(v));
    return v;
  }

  std::optional<double> OptionalNumber(const std::string& key) {
    const toml::node* node = Find(key);
    if (!node) return std::nullopt;
    return Number(key, *node);
  }

  std::optional<std::string> OptionalString(const std::string& key) {
    const toml::node* node = Find(key);
    if (!node) return std::nullopt;
    if (!node->is_string()) Fail(key, "must be a string");
    return *node->value<std::string>();
  }

  std::vector<double> List(const std::string& key, const toml::node& node) const {
    const toml::array* array = node.as_array();
    if (!array) Fail(key, "must be a list of numbers");
    std::vector<double> values;
    for (const toml::node& element : *array) values.push_back(Number(key, element));
    return values;
  }

  std::optional<std::vector<double>> OptionalList(const std::string& key) {
    const toml::node* node = Find(key);
    if (!node) return std::nullopt;
    return List(key, *node);
  }

  // A table given as a list of rows: `rows` x `columns` numbers, flattened row by row.
  std::vector<double> Table(const std::string& key, size_t rows, size_t columns) {
    const toml::node* node = Find(key);
    if (!node) Fail(key, "is missing");
    const toml::array* array = node->as_array();
    if (!array || array->size() != rows)
      Fail(key, "must be a list of " + std::to_string(rows) +
                    " rows, one per intended gray level, each a list of " +
                    std::to_string(columns) +
                    " leakage luminances (one per unintended gray level)");
    std::vector<double> values;
    for (size_t r = 0; r < rows; ++r) {
      const toml::node& row = *array->get(r);
      const std::vector<double> v = List(key, row);
      if (v.size() != columns)
        Fail(key, "row " + std::to_string(r + 1) + " has " + std::to_string(v.size()) +
                      " values; each row needs " + std::to_string(columns) +
                      " (one per unintended gray level)");
      values.insert(values.end(), v.begin(), v.end());
    }
    return values;
  }

  // Gray levels that rise strictly from 0 to 1.
  void GrayAxis(const std::string& key, const std::vector<double>& gray) const {
    if (gray.size() < 2) Fail(key, "needs at least two gray levels");
    if (gray.front() != 0 || gray.back() != 1)
      Fail(key, "must run from gray level 0 to 1 (fractions of the top gray level)");
    for (size_t i = 1; i < gray.size(); ++i)
      if (!(gray[i] > gray[i - 1]))
        Fail(key, "must rise strictly (entry " + std::to_string(i + 1) + ")");
  }

  // Keys in the file that no reader asked for.
  void Unknown() const {
    std::vector<std::pair<std::string, const toml::node*>> found;
    Collect(root_, "", found);
    for (const auto& [key, node] : found)
      if (!read_.count(key))
        throw Error(SourceLocation{source_, static_cast<int>(node->source().begin.line)},
                    "display profile: unknown key '" + key + "' (see docs/display.md)");
  }

 private:
  static void Collect(const toml::table& t, const std::string& prefix,
                      std::vector<std::pair<std::string, const toml::node*>>& out) {
    for (const auto& [k, v] : t) {
      const std::string key = prefix + std::string(k.str());
      if (const toml::table* sub = v.as_table())
        Collect(*sub, key + ".", out);
      else
        out.emplace_back(key, &v);
    }
  }

  const toml::table& root_;
  std::string source_;
  std::set<std::string> read_;
};

const char* kEye[2] = {"left", "right"};

// Linear interpolation of y over rising x, clamped to the ends.
double Interpolate(const std::vector<double>& x, const std::vector<double>& y, double at) {
  if (at <= x.front()) return y.front();
  if (at >= x.back()) return y.back();
  const auto above = std::upper_bound(x.begin(), x.end(), at);
  const size_t i = static_cast<size_t>(above - x.begin()) - 1;
  const double t = (at - x[i]) / (x[i + 1] - x[i]);
  return y[i] + t * (y[i + 1] - y[i]);
}

LuminanceResponse ReadLuminance(ProfileReader& r, int eye) {
  const std::string model = r.OptionalString("luminance.model").value_or("table");
  if (model == "gsdf" || model == "gamma") {
    const std::optional<double> l_min = r.OptionalNumber("luminance.l_min"),
                                l_max = r.OptionalNumber("luminance.l_max");
    if (!l_min || !l_max)
      r.Fail("luminance", "with model = \"" + model + "\" needs l_min and l_max");
    if (!(*l_min > 0 && *l_min < *l_max))
      r.Fail("luminance.l_min", "must be above 0 and below l_max");
    if (model == "gsdf") {
      if (*l_min < 0.05 || *l_max > 4000)
        r.Fail("luminance.l_min", "the GSDF covers 0.05 to 4000 cd/m^2");
      return LuminanceResponse::Gsdf(*l_min, *l_max);
    }
    const double gamma = r.OptionalNumber("luminance.gamma").value_or(2.2);
    if (!(gamma > 0 && gamma <= 10)) r.Fail("luminance.gamma", "must be in (0, 10]");
    return LuminanceResponse::Gamma(gamma, *l_min, *l_max);
  }
  if (model != "table") r.Fail("luminance.model", "must be \"table\", \"gsdf\" or \"gamma\"");
  const std::optional<std::vector<double>> gray = r.OptionalList("luminance.gray");
  if (!gray)
    r.Fail("luminance.gray", "is missing: a measured response needs the gray levels measured");
  r.GrayAxis("luminance.gray", *gray);
  // The right eye's table may be omitted when both eyes measure the same.
  const std::string key = std::string("luminance.") + kEye[eye];
  std::optional<std::vector<double>> l = r.OptionalList(key);
  if (!l && eye == 1) {
    l = r.OptionalList("luminance.left");
    if (!l) r.Fail("luminance.left", "is missing: the luminance measured at each gray level");
    return LuminanceResponse::Table(*gray, *l);
  }
  if (!l) r.Fail(key, "is missing: the luminance measured at each gray level");
  if (l->size() != gray->size())
    r.Fail(key, "has " + std::to_string(l->size()) + " values for " + std::to_string(gray->size()) +
                    " gray levels");
  if (l->front() < 0) r.Fail(key, "must not be negative");
  if (l->back() > kMaxLuminance)
    r.Fail(key, "reaches " + std::to_string(l->back()) + " cd/m^2, beyond the " +
                    std::to_string(static_cast<int64_t>(kMaxLuminance)) +
                    " cd/m^2 stereobs takes (a display gives at most a few thousand)");
  for (size_t i = 1; i < l->size(); ++i)
    if (!((*l)[i] > (*l)[i - 1]))
      r.Fail(key, "must rise with the gray level: " + std::to_string((*l)[i]) + " cd/m^2 at gray " +
                      std::to_string((*gray)[i]) + " is not above " + std::to_string((*l)[i - 1]) +
                      " at " + std::to_string((*gray)[i - 1]));
  return LuminanceResponse::Table(*gray, *l);
}

}  // namespace

double CrosstalkTable::operator()(double gi, double gu) const {
  gi = std::clamp(gi, 0.0, 1.0);
  gu = std::clamp(gu, 0.0, 1.0);
  const size_t n = unintended.size();
  auto cell = [&](const std::vector<double>& axis, double v) {
    const auto above = std::upper_bound(axis.begin() + 1, axis.end() - 1, v);
    const size_t i = static_cast<size_t>(above - axis.begin()) - 1;
    return std::pair{i, (v - axis[i]) / (axis[i + 1] - axis[i])};
  };
  const auto [i, ti] = cell(intended, gi);
  const auto [j, tj] = cell(unintended, gu);
  auto at = [&](size_t a, size_t b) { return leakage[a * n + b]; };
  const double low = at(i, j) + tj * (at(i, j + 1) - at(i, j)),
               high = at(i + 1, j) + tj * (at(i + 1, j + 1) - at(i + 1, j));
  return low + ti * (high - low);
}

double DisplayProfile::Leakage(int eye, double intended, double unintended) const {
  const auto e = static_cast<size_t>(eye);
  if (table) return (*table)[e](intended, unintended);
  const LuminanceResponse& other = luminance[1 - e];
  return ConstantLeakage(beta[e], other(unintended), other.black());
}

double DisplayProfile::RowScale(int eye, double fraction) const {
  if (rows.empty()) return 1;
  return Interpolate(rows, row_scale[static_cast<size_t>(eye)], fraction);
}

std::string ShippedDisplayProfileDirectory() {
  return std::string(STEREOBS_SOURCE_DIR) + "/data/display_profiles";
}

std::vector<std::string> ShippedDisplayProfiles() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(ShippedDisplayProfileDirectory(), ec))
    if (entry.path().extension() == ".toml") names.push_back(entry.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

DisplayProfile ReadDisplayProfile(const std::string& path_or_name) {
  std::string path = path_or_name;
  const bool is_name =
      path_or_name.find('/') == std::string::npos && fs::path(path_or_name).extension() != ".toml";
  if (is_name) path = ShippedDisplayProfileDirectory() + "/" + path_or_name + ".toml";
  std::error_code ec;
  if (is_name && !fs::exists(path, ec)) {
    std::string shipped;
    for (const std::string& n : ShippedDisplayProfiles())
      shipped += (shipped.empty() ? "" : ", ") + n;
    throw Error("cannot open display profile '" + path_or_name + "' (shipped profiles: " + shipped +
                "; or give a path to a .toml file)");
  }
  std::string text = ReadRegularFile(path, "display profile", kMaxTextFileBytes);
  DisplayProfile p = ParseDisplayProfile(text, path);
  p.path = path;
  p.text = std::move(text);
  return p;
}

DisplayProfile ParseDisplayProfile(const std::string& text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw Error(SourceLocation{source, static_cast<int>(e.source().begin.line)},
                "invalid TOML in display profile: " + std::string(e.description()));
  }
  ProfileReader r(root, source);
  DisplayProfile p;
  p.name = r.OptionalString("name").value_or("");
  if (p.name.empty()) r.Fail("name", "is missing: say which display the profile describes");
  p.source = r.OptionalString("source").value_or("");
  if (p.source.empty()) r.Fail("source", "is missing: say where the profile's numbers come from");
  if (!r.Find("luminance"))
    r.Fail("luminance", "is missing: a [luminance] table with the response");
  for (int e = 0; e < 2; ++e) p.luminance[static_cast<size_t>(e)] = ReadLuminance(r, e);

  // Crosstalk: constant betas, or gray-to-gray tables.
  const std::optional<std::vector<double>> intended = r.OptionalList("crosstalk.intended"),
                                           unintended = r.OptionalList("crosstalk.unintended");
  for (int e = 0; e < 2; ++e) {
    const std::string key = std::string("crosstalk.beta_") + kEye[e];
    const std::optional<double> beta = r.OptionalNumber(key);
    if (beta && (intended || unintended))
      r.Fail(
          key,
          "and the gray-to-gray table (crosstalk.intended, unintended) are two models; give one");
    if (beta && !(*beta >= -1 && *beta <= 1)) r.Fail(key, "must be in [-1, 1]");
    p.beta[static_cast<size_t>(e)] = beta.value_or(0);
  }
  if (intended || unintended) {
    if (!intended || !unintended)
      r.Fail(intended ? "crosstalk.unintended" : "crosstalk.intended",
             "is missing: a gray-to-gray table needs both gray axes");
    r.GrayAxis("crosstalk.intended", *intended);
    r.GrayAxis("crosstalk.unintended", *unintended);
    std::array<CrosstalkTable, 2> tables;
    for (int e = 0; e < 2; ++e) {
      CrosstalkTable& t = tables[static_cast<size_t>(e)];
      t.intended = *intended;
      t.unintended = *unintended;
      t.leakage =
          r.Table(std::string("crosstalk.") + kEye[e], intended->size(), unintended->size());
    }
    p.table = std::move(tables);
  }
  if (const std::optional<std::vector<double>> rows = r.OptionalList("crosstalk.rows")) {
    p.rows = *rows;
    r.GrayAxis("crosstalk.rows", p.rows);
    for (int e = 0; e < 2; ++e) {
      const std::string key = std::string("crosstalk.row_scale_") + kEye[e];
      const std::optional<std::vector<double>> scale = r.OptionalList(key);
      if (!scale) r.Fail(key, "is missing: crosstalk.rows needs a scale per row for each eye");
      if (scale->size() != p.rows.size())
        r.Fail(key, "has " + std::to_string(scale->size()) + " values for " +
                        std::to_string(p.rows.size()) + " rows");
      for (double v : *scale)
        if (v < 0) r.Fail(key, "must not be negative (it scales the crosstalk)");
      p.row_scale[static_cast<size_t>(e)] = *scale;
    }
  } else {
    for (const char* eye : kEye)
      if (r.Find(std::string("crosstalk.row_scale_") + eye))
        r.Fail(std::string("crosstalk.row_scale_") + eye,
               "needs crosstalk.rows, the row fractions");
  }

  p.ambient = r.OptionalNumber("ambient").value_or(0);
  if (p.ambient < 0) r.Fail("ambient", "must not be negative (cd/m^2)");
  if (p.ambient > kMaxLuminance)
    r.Fail("ambient",
           "must be at most " + std::to_string(static_cast<int64_t>(kMaxLuminance)) + " cd/m^2");
  for (int e = 0; e < 2; ++e) {
    const std::string key = std::string("glasses.transmission_") + kEye[e];
    const double t = r.OptionalNumber(key).value_or(1);
    if (!(t > 0 && t <= 1)) r.Fail(key, "must be in (0, 1]: the fraction of light the lens passes");
    p.transmission[static_cast<size_t>(e)] = t;
  }
  if (const std::optional<std::string> t = r.OptionalString("technology")) {
    if (*t != "none" && *t != "passive" && *t != "active")
      r.Fail("technology", "must be \"none\", \"passive\" or \"active\"");
    p.technology = *t == "passive"  ? Technology::kPassive
                   : *t == "active" ? Technology::kActive
                                    : Technology::kNone;
  }
  if (const std::optional<double> bits = r.OptionalNumber("bits")) {
    if (*bits != 8 && *bits != 10 && *bits != 12) r.Fail("bits", "must be 8, 10 or 12");
    p.bits = static_cast<int>(*bits);
  }
  if ((p.duty = r.OptionalNumber("duty")) && !(*p.duty > 0 && *p.duty <= 1))
    r.Fail("duty", "must be in (0, 1]");
  if ((p.pixel_pitch = r.OptionalNumber("pixel_pitch")) &&
      !(*p.pixel_pitch > 0 && *p.pixel_pitch <= 10))
    r.Fail("pixel_pitch", "must be in (0, 10] mm");
  if ((p.noise_stddev = r.OptionalNumber("noise_stddev")) && !(*p.noise_stddev >= 0))
    r.Fail("noise_stddev", "must not be negative (cd/m^2)");
  r.Unknown();
  return p;
}

}  // namespace stereobs::display
