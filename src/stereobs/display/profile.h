// A display profile: what a photometer measures of one stereo display, read from a TOML file
// (docs/display.md, "Display profiles"; shipped examples in data/display_profiles/).
//
//   - the luminance response of each eye, measured (gray level -> cd/m^2) or a model;
//   - crosstalk per eye: a constant beta of the other eye's luminance above black, or the
//     leakage luminance as a gray-to-gray table over (intended gray, unintended gray), negative
//     values allowed; optionally scaled row by row over the screen's height;
//   - ambient light reflected by the screen, and each eye's transmission of the glasses;
//   - optionally the technology, bit depth, duty, pixel pitch and display noise.
//
// What eye e (the other one o) receives, with gray levels g after the display's bit depth:
//   L_e = T_e (R_e(g_e) + s_e(y) X_e(g_e, g_o) + A)
//   X_e = beta_e (R_o(g_o) - R_o(0))  or  the table's bilinear value at (g_e, g_o)
// then the technology (passive rows show T_e (R_e(0) + A); active multiplies by the duty
// before the glasses), then display noise.
//
//   DisplayProfile p = ReadDisplayProfile("passive_polarized");   // or a path
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "stereobs/display/luminance.h"

namespace stereobs::display {

enum class Technology { kNone, kPassive, kActive };

// Leakage luminance (cd/m^2) over (intended gray, unintended gray), rows by intended gray;
// bilinear between the points, both axes running from 0 to 1.
struct CrosstalkTable {
  std::vector<double> intended, unintended;
  std::vector<double> leakage;  // intended.size() x unintended.size(), row by row

  double operator()(double intended_gray, double unintended_gray) const;
};

// The constant crosstalk model's leakage onto one eye: beta times the other eye's luminance
// above its black, in the precision the caller works in (the display's float pixels, the
// profile's description in double).
template <typename T>
T ConstantLeakage(T beta, T other, T other_black) {
  return beta * (other - other_black);
}

struct DisplayProfile {
  std::string name, source;  // what the profile is and where its numbers come from
  std::string path;          // the file it was read from
  std::string text;          // the file's contents, for the record of a study
  std::array<LuminanceResponse, 2> luminance{LuminanceResponse::Gamma(1, 1, 2),
                                             LuminanceResponse::Gamma(1, 1, 2)};  // [left, right]
  std::array<double, 2> beta{};  // constant crosstalk, without a table
  std::optional<std::array<CrosstalkTable, 2>> table;
  // Crosstalk over the screen's height: scale[e][i] at row fraction rows[i] (0 the top row,
  // 1 the bottom row), linear between; empty: 1 everywhere.
  std::vector<double> rows;
  std::array<std::vector<double>, 2> row_scale;
  double ambient = 0;                        // cd/m^2
  std::array<double, 2> transmission{1, 1};  // of the glasses, per eye
  std::optional<Technology> technology;
  std::optional<int> bits;
  std::optional<double> duty, pixel_pitch;
  std::optional<double> noise_stddev;  // cd/m^2, the panel's noise per pixel and frame

  // The crosstalk scale of eye e at row fraction f.
  double RowScale(int eye, double fraction) const;
  // The leakage luminance onto eye `eye` (cd/m^2) at its intended gray and the other eye's
  // (unintended) gray, at the top row: the table's, or the constant model's (ConstantLeakage).
  double Leakage(int eye, double intended, double unintended) const;
  bool HasRowScale() const { return !rows.empty(); }
};

// The shipped profiles' names, and the directory holding them.
std::vector<std::string> ShippedDisplayProfiles();
std::string ShippedDisplayProfileDirectory();

// Reads a profile from a file path, or a shipped profile by name. Errors name the file, the
// line and the key: unknown keys, wrong types, NaN or infinite numbers, tables of the wrong
// shape, gray axes that do not rise from 0 to 1, luminance that does not rise with gray level.
DisplayProfile ReadDisplayProfile(const std::string& path_or_name);
DisplayProfile ParseDisplayProfile(const std::string& toml, const std::string& source_name);

}  // namespace stereobs::display
