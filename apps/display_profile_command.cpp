// stereobs display-profile: what a display profile says, as text, and as plots of its curves
// (luminance per eye, the crosstalk surface of each eye, the crosstalk over the screen's height).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.h"
#include "stereobs/core/error.h"
#include "stereobs/core/process.h"
#include "stereobs/display/profile.h"
#include "stereobs/io/config_json.h"

namespace stereobs::app {
namespace {

namespace fs = std::filesystem;
using display::DisplayProfile;

constexpr int kCurvePoints = 65;  // gray levels sampled for the curves
constexpr int kSurfacePoints = 33;

// Leakage luminance into eye e at (intended, unintended) gray, cd/m^2, before the row scale.
double Leakage(const DisplayProfile& p, int e, double intended, double unintended) {
  return p.Leakage(e, intended, unintended);
}

std::string Describe(const DisplayProfile& p) {
  std::ostringstream os;
  char line[256];
  os << "profile: " << p.name << "\nfile: " << p.path << "\nsource: " << p.source << "\n";
  const char* tech = !p.technology                                    ? "from the configuration"
                     : *p.technology == display::Technology::kPassive ? "passive"
                     : *p.technology == display::Technology::kActive  ? "active"
                                                                      : "none";
  os << "technology: " << tech;
  if (p.duty) os << " (duty " << *p.duty << ")";
  if (p.bits) os << ", " << *p.bits << " bits";
  if (p.pixel_pitch) os << ", pixel pitch " << *p.pixel_pitch << " mm";
  if (p.noise_stddev) os << ", noise " << *p.noise_stddev << " cd/m^2";
  os << "\nambient: " << p.ambient << " cd/m^2; glasses transmission: left " << p.transmission[0]
     << ", right " << p.transmission[1] << "\n";
  os << "luminance at the screen, cd/m^2:\n   gray      left     right\n";
  for (double g : {0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0}) {
    std::snprintf(line, sizeof line, "  %5.3f  %8.3f  %8.3f\n", g, p.luminance[0](g),
                  p.luminance[1](g));
    os << line;
  }
  os << "crosstalk: " << (p.table ? "gray-to-gray leakage tables" : "constant beta per eye")
     << (p.HasRowScale() ? ", scaled over the screen's height" : "") << "\n";
  for (int e = 0; e < 2; ++e) {
    const display::LuminanceResponse& other = p.luminance[static_cast<size_t>(1 - e)];
    // Woods' system crosstalk: the leakage of the other eye's white onto this eye's black,
    // over the other eye's white above black.
    std::snprintf(line, sizeof line,
                  "  %s eye: leakage %.4g cd/m^2 at black under white (system crosstalk %.2f %%)",
                  e == 0 ? "left" : "right", Leakage(p, e, 0, 1),
                  100 * Leakage(p, e, 0, 1) / (other(1) - other.black()));
    os << line;
    double lowest = 0;
    for (int i = 0; i < kSurfacePoints; ++i)
      for (int j = 0; j < kSurfacePoints; ++j)
        lowest =
            std::min(lowest, Leakage(p, e, i / (kSurfacePoints - 1.0), j / (kSurfacePoints - 1.0)));
    if (lowest < 0) {
      std::snprintf(line, sizeof line, "; negative down to %.4g cd/m^2", lowest);
      os << line;
    }
    if (p.HasRowScale()) {
      std::snprintf(line, sizeof line, "; row scale %.3g at the top, %.3g at the bottom",
                    p.RowScale(e, 0), p.RowScale(e, 1));
      os << line;
    }
    os << "\n";
  }
  for (int e = 0; e < 2; ++e) {
    // What the eye sees of white and black through the glasses, with the ambient light.
    const double t = p.transmission[static_cast<size_t>(e)];
    const double white = t * (p.luminance[static_cast<size_t>(e)](1) + p.ambient),
                 black = t * (p.luminance[static_cast<size_t>(e)].black() + p.ambient);
    std::snprintf(line, sizeof line,
                  "  %s eye through the glasses: white %.4g, black %.4g cd/m^2 (contrast %.0f:1)\n",
                  e == 0 ? "left" : "right", white, black, white / black);
    os << line;
  }
  return os.str();
}

nlohmann::json Sampled(const DisplayProfile& p) {
  nlohmann::json doc;
  doc["name"] = p.name;
  doc["source"] = p.source;
  doc["file"] = p.path;
  std::vector<double> gray;
  for (int i = 0; i < kCurvePoints; ++i) gray.push_back(i / (kCurvePoints - 1.0));
  doc["gray"] = gray;
  std::vector<double> axis;
  for (int i = 0; i < kSurfacePoints; ++i) axis.push_back(i / (kSurfacePoints - 1.0));
  doc["surface_gray"] = axis;
  for (int e = 0; e < 2; ++e) {
    const char* eye = e == 0 ? "left" : "right";
    std::vector<double> l;
    for (double g : gray) l.push_back(p.luminance[static_cast<size_t>(e)](g));
    doc["luminance"][eye] = l;
    std::vector<std::vector<double>> surface;
    for (double gi : axis) {
      std::vector<double> row;
      for (double gu : axis) row.push_back(Leakage(p, e, gi, gu));
      surface.push_back(row);
    }
    doc["leakage"][eye] = surface;  // [intended][unintended], cd/m^2
    std::vector<double> scale;
    for (double f : axis) scale.push_back(p.RowScale(e, f));
    doc["row_scale"][eye] = scale;
  }
  doc["ambient"] = p.ambient;
  doc["transmission"] = {p.transmission[0], p.transmission[1]};
  return doc;
}

}  // namespace

void AddDisplayProfileCommand(CLI::App& app) {
  struct Options {
    std::string profile, out;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand(
      "display-profile",
      "Print a display profile (a shipped name or a TOML file) and, with --out, plot its "
      "luminance curves and crosstalk surfaces");
  command->add_option("profile", options->profile, "Shipped profile name or profile file")
      ->required();
  command->add_option("--out", options->out,
                      "Directory for profile.json (the sampled curves) and profile.png");
  command->final_callback([options] {
    const DisplayProfile p = display::ReadDisplayProfile(options->profile);
    std::cout << Describe(p) << std::flush;
    if (!std::cout) throw Error("cannot write the profile to standard output");
    if (options->out.empty()) return;
    std::error_code ec;
    fs::create_directories(options->out, ec);
    if (ec) throw Error("cannot create '" + options->out + "': " + ec.message());
    io::WriteJson((fs::path(options->out) / "profile.json").string(), Sampled(p));
    const std::string script =
        std::string(STEREOBS_SOURCE_DIR) + "/scripts/plot_display_profile.py";
    const std::string python = "/usr/bin/python3";
    if (!fs::exists(python) || !fs::exists(script))
      throw Error("the plots need " + python + " and " + script);
    if (RunProgram({python, script, options->out}) != 0)
      throw Error("plotting the profile failed (" + script + ")");
  });
}

}  // namespace stereobs::app
