// stereobs mrmc on a reader study directory: the readers' analysis beside the model observers'
// on the same cases, each reader's efficiency against each model, and the CHO's internal noise
// calibrated to the readers (docs/readers.md#what-the-analysis-reports).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "stereobs/readers/readings.h"
#include "stereobs/stats/mrmc.h"

namespace stereobs::app {

// A figure for mrmc.json: the number, or null when it is not finite (an infinite d').
nlohmann::json Number(double v);

// The analysis of any readings as mrmc.json holds it, and as the console shows it.
nlohmann::json MrmcJson(const stats::MrmcAnalysis& a, const stats::Readings& r,
                        const std::string& source);
std::string MrmcTable(const stats::MrmcAnalysis& a, const stats::Readings& r);

struct ReaderAnalysis {
  nlohmann::json doc;   // mrmc.json
  std::string console;  // the table printed
  std::string html;     // report.html
};
// With 2 or more complete readers of a rating study, it holds the readers' Obuchowski-Rockette
// analysis as MrmcJson writes it ("readers_mrmc").
ReaderAnalysis AnalyzeReaderStudy(const readers::StudyReadings& r, double confidence,
                                  const std::string& source);

}  // namespace stereobs::app
