#include "stereobs/io/xlsx.h"

#include <array>
#include <cmath>
#include <cstdio>

#include "stereobs/core/error.h"
#include "stereobs/io/atomic_file.h"

namespace stereobs::io {
namespace {

std::array<uint32_t, 256> CrcTable() {
  std::array<uint32_t, 256> t{};
  for (uint32_t n = 0; n < 256; ++n) {
    uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[n] = c;
  }
  return t;
}

void Put16(std::string& out, uint32_t v) {
  out += static_cast<char>(v & 0xff);
  out += static_cast<char>((v >> 8) & 0xff);
}

void Put32(std::string& out, uint32_t v) {
  Put16(out, v & 0xffff);
  Put16(out, v >> 16);
}

// Text as XML character data: the five special characters escaped, control characters other
// than tab and newline (not allowed in XML 1.0) refused.
std::string Escaped(std::string_view text) {
  std::string out;
  for (char ch : text) {
    switch (ch) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20 && ch != '\t' && ch != '\n')
          throw Error("a spreadsheet cell holds a control character");
        out += ch;
    }
  }
  return out;
}

// "A", "B", ..., "Z", "AA": the column letters of 0-based column c.
std::string ColumnName(size_t c) {
  std::string name;
  for (size_t n = c + 1; n > 0; n = (n - 1) / 26)
    name.insert(name.begin(), static_cast<char>('A' + (n - 1) % 26));
  return name;
}

std::string SheetXml(const Sheet& sheet) {
  std::string xml =
      "<?xml version=\"1.0\" encoding=\"UTF-8\" standalone=\"yes\"?>\n"
      "<worksheet xmlns=\"http://schemas.openxmlformats.org/spreadsheetml/2006/main\">"
      "<sheetData>";
  for (size_t r = 0; r < sheet.rows.size(); ++r) {
    const std::string row = std::to_string(r + 1);
    xml += "<row r=\"" + row + "\">";
    for (size_t c = 0; c < sheet.rows[r].size(); ++c) {
      const std::string ref = ColumnName(c) + row;
      if (const double* v = std::get_if<double>(&sheet.rows[r][c])) {
        if (!std::isfinite(*v))
          throw Error("sheet '" + sheet.name + "' cell " + ref + " is not a finite number");
        char number[32];
        std::snprintf(number, sizeof number, "%.17g", *v);
        xml += "<c r=\"" + ref + "\"><v>" + number + "</v></c>";
      } else {
        xml += "<c r=\"" + ref + "\" t=\"inlineStr\"><is><t>" +
               Escaped(std::get<std::string>(sheet.rows[r][c])) + "</t></is></c>";
      }
    }
    xml += "</row>";
  }
  return xml + "</sheetData></worksheet>\n";
}

struct Member {
  std::string name, data;
};

// A zip archive of stored members (no compression), no extra fields, DOS time 1980-01-01.
std::string Zip(const std::vector<Member>& members) {
  std::string out, directory;
  for (const Member& m : members) {
    const uint32_t crc = Crc32(m.data);
    const auto size = static_cast<uint32_t>(m.data.size());
    const auto offset = static_cast<uint32_t>(out.size());
    auto common = [&](std::string& s) {
      Put16(s, 20);    // version needed
      Put16(s, 0);     // flags
      Put16(s, 0);     // stored
      Put16(s, 0);     // time
      Put16(s, 0x21);  // date: 1980-01-01
      Put32(s, crc);
      Put32(s, size);  // compressed
      Put32(s, size);  // uncompressed
      Put16(s, static_cast<uint32_t>(m.name.size()));
      Put16(s, 0);  // extra
    };
    Put32(out, 0x04034b50);
    common(out);
    out += m.name;
    out += m.data;
    Put32(directory, 0x02014b50);
    Put16(directory, 20);  // made by
    common(directory);
    Put16(directory, 0);  // comment
    Put16(directory, 0);  // disk
    Put16(directory, 0);  // internal attributes
    Put32(directory, 0);  // external attributes
    Put32(directory, offset);
    directory += m.name;
  }
  const auto directory_at = static_cast<uint32_t>(out.size());
  out += directory;
  Put32(out, 0x06054b50);
  Put16(out, 0);
  Put16(out, 0);
  Put16(out, static_cast<uint32_t>(members.size()));
  Put16(out, static_cast<uint32_t>(members.size()));
  Put32(out, static_cast<uint32_t>(directory.size()));
  Put32(out, directory_at);
  Put16(out, 0);
  if (out.size() > 0xffffffffull) throw Error("a workbook larger than 4 GiB");
  return out;
}

}  // namespace

uint32_t Crc32(std::string_view bytes) {
  static const std::array<uint32_t, 256> table = CrcTable();
  uint32_t c = 0xffffffffu;
  for (char ch : bytes) c = table[(c ^ static_cast<unsigned char>(ch)) & 0xff] ^ (c >> 8);
  return c ^ 0xffffffffu;
}

std::string XlsxBytes(const std::vector<Sheet>& sheets) {
  if (sheets.empty()) throw Error("a workbook needs a sheet");
  const char* const kHeader = "<?xml version=\"1.0\" encoding=\"UTF-8\" standalone=\"yes\"?>\n";
  std::string types =
      std::string(kHeader) +
      "<Types xmlns=\"http://schemas.openxmlformats.org/package/2006/content-types\">"
      "<Default Extension=\"rels\" "
      "ContentType=\"application/vnd.openxmlformats-package.relationships+xml\"/>"
      "<Default Extension=\"xml\" ContentType=\"application/xml\"/>"
      "<Override PartName=\"/xl/workbook.xml\" "
      "ContentType=\"application/"
      "vnd.openxmlformats-officedocument.spreadsheetml.sheet.main+xml\"/>";
  std::string workbook = std::string(kHeader) +
                         "<workbook xmlns=\"http://schemas.openxmlformats.org/spreadsheetml/2006/"
                         "main\" xmlns:r=\"http://schemas.openxmlformats.org/officeDocument/2006/"
                         "relationships\"><sheets>";
  std::string rels = std::string(kHeader) +
                     "<Relationships "
                     "xmlns=\"http://schemas.openxmlformats.org/package/2006/relationships\">";
  std::vector<Member> members;
  for (size_t k = 0; k < sheets.size(); ++k) {
    const std::string& name = sheets[k].name;
    if (name.empty() || name.size() > 31 || name.find_first_of("[]:*?/\\") != std::string::npos)
      throw Error("'" + name + "' is not a sheet name (1 to 31 characters, none of []:*?/\\)");
    const std::string n = std::to_string(k + 1);
    types += "<Override PartName=\"/xl/worksheets/sheet" + n +
             ".xml\" ContentType=\"application/"
             "vnd.openxmlformats-officedocument.spreadsheetml.worksheet+xml\"/>";
    workbook +=
        "<sheet name=\"" + Escaped(name) + "\" sheetId=\"" + n + "\" r:id=\"rId" + n + "\"/>";
    rels += "<Relationship Id=\"rId" + n +
            "\" Type=\"http://schemas.openxmlformats.org/officeDocument/2006/relationships/"
            "worksheet\" Target=\"worksheets/sheet" +
            n + ".xml\"/>";
    members.push_back({"xl/worksheets/sheet" + n + ".xml", SheetXml(sheets[k])});
  }
  types += "</Types>\n";
  workbook += "</sheets></workbook>\n";
  rels += "</Relationships>\n";
  const std::string root =
      std::string(kHeader) +
      "<Relationships xmlns=\"http://schemas.openxmlformats.org/package/2006/relationships\">"
      "<Relationship Id=\"rId1\" "
      "Type=\"http://schemas.openxmlformats.org/officeDocument/2006/relationships/"
      "officeDocument\" Target=\"xl/workbook.xml\"/></Relationships>\n";
  members.insert(members.begin(), {{"[Content_Types].xml", types},
                                   {"_rels/.rels", root},
                                   {"xl/workbook.xml", workbook},
                                   {"xl/_rels/workbook.xml.rels", rels}});
  return Zip(members);
}

void WriteXlsx(const std::string& path, const std::vector<Sheet>& sheets) {
  WriteTextFile(path, XlsxBytes(sheets));
}

}  // namespace stereobs::io
