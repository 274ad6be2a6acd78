// A reader study's answers as readings for the analysis (stats/mrmc.h, stats/human_model.h):
// the readers' test answers from their journals, the model observers' ratings of the same cases
// (models.csv), and what calibration.json holds for the internal noise.
//
//   StudyReadings r = ReadStudyReadings("out/readers");
//   stats::MrmcAnalysis a = stats::AnalyzeMrmc(r.readers, 0.95);
#pragma once

#include <Eigen/Dense>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "stereobs/readers/reader_study.h"
#include "stereobs/stats/mrmc.h"

namespace stereobs::readers {

// One model observer of calibration.json: its channel covariance and mean difference.
struct CalibrationModel {
  std::string observer, reader, modality;
  double internal_noise = 0;  // the study's
  Eigen::MatrixXd covariance;
  Eigen::VectorXd mean_difference;
};

struct StudyReadings {
  ReaderTask task = ReaderTask::kRating;
  // Rating: readers who answered every test case in every modality, and the model observers
  // that read every modality (by kind), over the study's test cases. 2AFC: ratings are 1 for a
  // correct choice and 0 for a wrong one (the models: 1/2 for a tie), one "case" per trial,
  // truth all 1.
  stats::Readings readers, models;
  // Every model observer's ratings by modality, complete or not: [reader][modality] -> per case.
  std::map<std::string, std::map<std::string, std::vector<double>>> model_ratings;
  // Readers left out, with why: "bob: 14 of 24 test answers".
  std::vector<std::string> incomplete;
  std::vector<CalibrationModel> calibration;
};

StudyReadings ReadStudyReadings(const std::filesystem::path& dir);

// Whether `path` is a reader study directory (it holds study.json).
bool IsReaderStudy(const std::filesystem::path& path);

}  // namespace stereobs::readers
