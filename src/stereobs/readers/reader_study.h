// A reader study: the cases human readers see on a real stereo display, made from a study's own
// reproducible images, and what a session needs to show them (docs/readers.md).
//
// A reader study directory holds
//   study.json     the manifest: the task, the scale, the cues, the modalities, the images of
//                  every case and training case (never their truth), and each file's size and
//                  checksum;
//   cases/         each case's left and right image as the screen receives them (8- or 16-bit
//                  gray levels, PNG);
//   truth.json     each case's truth and image, and each 2AFC trial's signal interval: read by
//                  the server for training feedback and by the analysis, never served;
//   models.csv     the study's model observers' test statistics on the same cases
//                  (reader,modality,case,truth,rating);
//   calibration.json  the channel covariance and template of each observer whose internal noise
//                  can be calibrated against the readers;
//   readers.json   the readers, each with the token of their link, their seed and block order;
//   journals/      one journal per reader (session.h).
//
//   ReaderStudyOptions options;                     // --task, --cases, --crosstalk, ...
//   MakeReaderStudy(config, options, "out/readers", false);
//   ReaderStudy study = ReaderStudy::Load("out/readers");
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "stereobs/core/config.h"

namespace stereobs::readers {

// What readers do with each case.
enum class ReaderTask {
  kRating,  // one case at a time: signal present? on the study's scale (the ROC data)
  kTwoAfc,  // two cases in turn, one with the signal: which interval held it?
};
const char* TaskName(ReaderTask task);

// The rating scale of the rating task.
enum class RatingScale {
  kFive,     // 1 (surely absent) .. 5 (surely present), integers
  kHundred,  // a slider 0 .. 100, integers
};
const char* ScaleName(RatingScale scale);

// Whether the images carry the display model's simulated crosstalk: for a viewer with none of
// its own (a mirror stereoscope, a headset), or none, where the physical display adds its own.
enum class CrosstalkInImages { kSimulated, kNone };

// The presentation modes a session may use (docs/readers.md): side by side (full width, crossed
// for free viewing, half width for 3D TVs), top-bottom (full and half height), row- and
// column-interleaved (passive and autostereoscopic monitors: even rows or columns hold the left
// image), red-cyan anaglyph, and "2d", a plain monitor, which shows one eye's image only.
const std::vector<std::string>& PresentationModes();
bool IsStereoMode(const std::string& mode);  // every mode but "2d"

struct ReaderStudyOptions {
  ReaderTask task = ReaderTask::kRating;
  RatingScale scale = RatingScale::kFive;
  int64_t cases = 50;          // test cases per class (2AFC: trials)
  int64_t training_cases = 3;  // training cases per class (2AFC: trials), shown with feedback
  int bits = 8;                // of the PNGs: 8 or 16
  std::optional<CrosstalkInImages> crosstalk;  // must be chosen
  // What each reader reads every case in, one block per modality: "stereo" (both images),
  // "left" or "right" (that eye's image to both eyes: the 2D control).
  std::vector<std::string> modalities = {"stereo", "left"};
  bool cue = true;                   // location-known-exactly marks around each eye's ROI
  std::optional<double> time_limit;  // seconds each case (2AFC: each interval) is shown
  std::optional<uint64_t> seed;      // of the case ids and orders; default: the study's seed
  std::vector<std::string> readers;  // readers registered now (more may be added by serve)
  int64_t point = -1;                // the sweep point, required when the study sweeps
  // A finished study of this configuration (stereobs run --out DIR): its test statistics of the
  // cases must equal this run's, bit for bit, or nothing is written.
  std::string from_study;
  int threads = 0;
};

// Runs the configuration's detection study (one point), then writes the reader study into
// `dir` (an OutputDirectory: refused when it holds files, unless `force`). The cases are the
// point's first test images of each class, the training cases its first training images; the
// models' ratings are the study's own test statistics of the same images.
void MakeReaderStudy(const Config& config, const ReaderStudyOptions& options,
                     const std::string& dir, bool force);

// One case as the manifest lists it.
struct StudyCase {
  std::string id;
  std::array<std::string, 2> image;  // [left, right], relative to the study directory
};
// A 2AFC trial: two cases shown in turn.
struct Trial {
  std::string id;
  std::array<std::string, 2> interval;  // case ids
};
// One eye's region of interest in frame pixels, for the cue.
struct CueBox {
  int64_t x0 = 0, y0 = 0, size = 0;
};

// What a case or trial is, by truth.json: 1 signal present (2AFC: the signal's interval, 1 or 2).
struct Truth {
  std::map<std::string, int> cases;  // test and training cases: 0 absent, 1 present
  std::map<std::string, int> trials;
  std::map<std::string, std::string> images;  // case id -> "present 1753"
};

// A reader study directory, read and checked: the manifest's form, every image inside the
// directory with the size and checksum recorded, and the truth of every case.
class ReaderStudy {
 public:
  static ReaderStudy Load(const std::filesystem::path& dir);

  const std::filesystem::path& dir() const { return dir_; }
  ReaderTask task() const { return task_; }
  RatingScale scale() const { return scale_; }
  const std::vector<std::string>& modalities() const { return modalities_; }
  // Rating: the test cases; 2AFC: every case the trials show.
  const std::vector<StudyCase>& cases() const { return cases_; }
  const std::vector<StudyCase>& training_cases() const { return training_; }
  const std::vector<Trial>& trials() const { return trials_; }
  const std::vector<Trial>& training_trials() const { return training_trials_; }
  const Truth& truth() const { return truth_; }
  const StudyCase* FindCase(const std::string& id) const;  // a test or training case
  const Trial* FindTrial(const std::string& id) const;     // a test or training trial
  // The manifest as the page receives it: nothing about the truth.
  const std::string& manifest_text() const { return manifest_text_; }
  uint64_t seed() const { return seed_; }
  std::optional<double> time_limit() const { return time_limit_; }

  // Whether `rating` is on the scale (rating task).
  bool OnScale(double rating) const;

 private:
  std::filesystem::path dir_;
  ReaderTask task_ = ReaderTask::kRating;
  RatingScale scale_ = RatingScale::kFive;
  std::vector<std::string> modalities_;
  std::vector<StudyCase> cases_, training_;
  std::vector<Trial> trials_, training_trials_;
  std::set<std::string> case_ids_;
  Truth truth_;
  std::string manifest_text_;
  uint64_t seed_ = 0;
  std::optional<double> time_limit_;
};

// The 16 hex digits of Checksum64(bytes) (core/bytes.h): how the manifest records each image
// and a journal line its fields.
std::string ChecksumHex(std::string_view bytes);

// The format name study.json carries.
inline constexpr const char* kReaderStudyFormat = "stereobs reader study 1";

}  // namespace stereobs::readers
