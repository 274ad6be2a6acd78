// A minimal Office Open XML workbook (.xlsx) writer: sheets of numbers and text, no styles, as
// RJafroc's DfReadDataFile (through readxl) and spreadsheet programs read them. The archive is
// a zip of uncompressed (stored) members with their CRC-32s; text cells are inline strings.
//
//   io::Sheet truth{"Truth", {{"CaseID", "LesionID"}, {1.0, 0.0}}};
//   io::WriteXlsx("ratings.xlsx", {truth});
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace stereobs::io {

using Cell = std::variant<double, std::string>;

struct Sheet {
  std::string name;  // at most 31 characters, none of []:*?/\ (an Error otherwise)
  std::vector<std::vector<Cell>> rows;
};

// The workbook's bytes; an Error when a name is not a valid sheet name, or a number is not
// finite.
std::string XlsxBytes(const std::vector<Sheet>& sheets);
// Written to a temporary name, checked and renamed (io/atomic_file.h).
void WriteXlsx(const std::string& path, const std::vector<Sheet>& sheets);

// The CRC-32 of the zip format (polynomial 0xEDB88320, reflected), for tests.
uint32_t Crc32(std::string_view bytes);

}  // namespace stereobs::io
