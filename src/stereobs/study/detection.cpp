#include "stereobs/study/detection.h"

#include <algorithm>
#include <cmath>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/core/parallel.h"
#include "stereobs/io/atomic_file.h"
#include "stereobs/io/npy.h"
#include "stereobs/io/png.h"
#include "stereobs/io/stereo_images.h"
#include "stereobs/observer/observer_config.h"
#include "stereobs/study/comparisons.h"
#include "stereobs/study/results.h"
#include "stereobs/study/run.h"

namespace stereobs::study {
namespace {

namespace fs = std::filesystem;

enum Phase : size_t { kExample = 0, kTrain = 1, kTest = 2 };

// The example pair's image.
constexpr object::ImageKey kExampleKey{object::Hypothesis::kPresent, 0};

// summary.csv's columns after the point and one per swept key: each SNR named for what it is.
constexpr const char* kCsvColumns =
    "parameters,observer,dimension,snr_ideal_plug_in,snr_ideal_corrected,snr_ideal_ci_low,"
    "snr_ideal_ci_high,snr_held_out,snr_held_out_ci_low,snr_held_out_ci_high,auc_held_out,"
    "auc_held_out_ci_low,auc_held_out_ci_high,auc_gaussian_from_held_out_snr,snr_correction,"
    "efficiency_ideal,efficiency_held_out\n";

void WriteMatrix(const fs::path& npy, const fs::path& png, const Eigen::MatrixXd& m) {
  std::vector<double> values(static_cast<size_t>(m.size()));
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      values[static_cast<size_t>(r * m.cols() + c)] = m(r, c);
  io::WriteNpy(npy.string(), values, {m.rows(), m.cols()});
  // Gray from -max|K| (black) through 0 (mid gray) to +max|K| (white).
  const double scale = std::max(1e-300, m.cwiseAbs().maxCoeff());
  Image<uint8_t> img(m.cols(), m.rows());
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      img(c, r) = static_cast<uint8_t>(std::lround(127.5 + 127.5 * m(r, c) / scale));
  io::WritePngGray(png.string(), img);
}

std::string FileName(const std::string& observer) {
  std::string file = observer;
  for (char& ch : file)
    if (ch == ':') ch = '_';
  return file;
}

void WriteTestStatistics(const fs::path& dir, size_t index, const std::string& label,
                         const StudyResult& result) {
  const auto n = [&](int h) { return result.observers.front().statistics[h].size(); };
  auto case_id = [&](int h, size_t k) {
    return std::string(h ? "present_" : "absent_") +
           std::to_string(result.first_test + static_cast<int64_t>(k));
  };
  // One row per test image: its class and every observer's statistic.
  std::string csv = "case,truth";
  for (const ObserverResult& r : result.observers) {
    csv += ',';
    csv += r.spec.name;
  }
  csv += "\n";
  for (int h = 0; h < 2; ++h)
    for (size_t k = 0; k < n(h); ++k) {
      csv += case_id(h, k);
      csv += ',';
      csv += std::to_string(h);
      for (const ObserverResult& r : result.observers) {
        csv += ',';
        csv += CsvNumber(r.statistics[h][k]);
      }
      csv += '\n';
    }
  io::WriteTextFile((dir / "test_statistics.csv").string(), csv);
  // iMRMC's input: a free-text description with the experiment's size, then "BEGIN DATA:" and
  // rows reader,case,modality,score; the truth rows have reader -1 and modality 0. Readers are
  // the observers' kinds and modalities their inputs, so that stereo against one eye is a
  // comparison of modalities read by the same readers.
  std::vector<std::string> readers, modalities;
  for (const ObserverResult& r : result.observers) {
    const std::string kind = r.spec.kind->name(), view = observer::ViewName(r.spec.view);
    if (std::find(readers.begin(), readers.end(), kind) == readers.end()) readers.push_back(kind);
    if (std::find(modalities.begin(), modalities.end(), view) == modalities.end())
      modalities.push_back(view);
  }
  std::string imrmc = "stereobs " STEREOBS_VERSION ": the test statistics of point " +
                      std::to_string(index) + (label.empty() ? "" : " (" + label + ")") +
                      "; readers are the model observers' kinds, modalities their inputs, cases "
                      "the test images (truth 1: signal present)\n";
  imrmc += "N0=" + std::to_string(n(0)) + "\nN1=" + std::to_string(n(1)) +
           "\nNR=" + std::to_string(readers.size()) + "\nNM=" + std::to_string(modalities.size()) +
           "\n\nBEGIN DATA:\n";
  for (int h = 0; h < 2; ++h)
    for (size_t k = 0; k < n(h); ++k) {
      imrmc += "-1,";
      imrmc += case_id(h, k);
      imrmc += ",0,";
      imrmc += std::to_string(h);
      imrmc += '\n';
    }
  for (const ObserverResult& r : result.observers)
    for (int h = 0; h < 2; ++h)
      for (size_t k = 0; k < n(h); ++k) {
        imrmc += r.spec.kind->name();
        imrmc += ',';
        imrmc += case_id(h, k);
        imrmc += ',';
        imrmc += observer::ViewName(r.spec.view);
        imrmc += ',';
        imrmc += CsvNumber(r.statistics[h][k]);
        imrmc += '\n';
      }
  io::WriteTextFile((dir / "test_statistics.imrmc").string(), imrmc);
}

// Test statistics [observer][class][begin .. end) as bytes, and back into the same slots (an
// Error when the bytes hold another range).
void WriteStatistics(ByteWriter& w, const observer::Statistics& s, int64_t begin, int64_t end) {
  for (const auto& classes : s)
    for (const std::vector<double>& v : classes)
      w.PutArray(v.data() + begin, static_cast<size_t>(end - begin));
}

void ReadStatistics(ByteReader& r, observer::Statistics& s, int64_t begin, int64_t end) {
  for (auto& classes : s)
    for (std::vector<double>& v : classes) {
      const std::vector<double> part = r.GetArray<double>();
      if (static_cast<int64_t>(part.size()) != end - begin)
        r.Fail("statistics of another range of images");
      std::copy(part.begin(), part.end(), v.begin() + begin);
    }
}

void WriteImage(ByteWriter& w, const Image<float>& image) {
  for (int64_t v : {image.width(), image.height(), image.x0(), image.y0(), image.frame_width(),
                    image.frame_height()})
    w.Put<int64_t>(v);
  w.PutArray(image.data(), static_cast<size_t>(image.size()));
}

Image<float> ReadImage(ByteReader& r) {
  int64_t v[6];
  for (int64_t& x : v) x = r.Get<int64_t>();
  if (v[0] < 0 || v[1] < 0 || v[2] < 0 || v[3] < 0 || v[2] + v[0] > v[4] || v[3] + v[1] > v[5])
    r.Fail("an example image of impossible size");
  const std::vector<float> pixels = r.GetArray<float>();
  if (static_cast<int64_t>(pixels.size()) != v[0] * v[1]) r.Fail("an example image's pixels");
  Image<float> image(v[0], v[1]);
  std::copy(pixels.begin(), pixels.end(), image.data());
  image.PlaceIn(v[2], v[3], v[4], v[5]);
  return image;
}

void WriteExample(ByteWriter& w, const ExamplePair& e) {
  WriteImage(w, e.shown.left);
  WriteImage(w, e.shown.right);
  w.Put<float>(e.png_scale);
  w.Put<float>(e.png_offset);
  w.PutString(e.units);
}

ExamplePair ReadExample(ByteReader& r) {
  ExamplePair e;
  e.shown.left = ReadImage(r);
  e.shown.right = ReadImage(r);
  e.png_scale = r.Get<float>();
  e.png_offset = r.Get<float>();
  e.units = r.GetString();
  return e;
}

void WriteStrings(ByteWriter& w, const std::vector<std::string>& strings) {
  w.Put<uint64_t>(strings.size());
  for (const std::string& s : strings) w.PutString(s);
}

std::vector<std::string> ReadStrings(ByteReader& r, uint64_t most) {
  const uint64_t n = r.Get<uint64_t>();
  if (n > most) r.Fail("more background draws than images");
  std::vector<std::string> strings;
  strings.reserve(n);
  for (uint64_t k = 0; k < n; ++k) strings.push_back(r.GetString());
  return strings;
}

// An example unit's result: its band as rendered, and with the last band the images' draws.
struct ExampleUnit final : UnitResult {
  render::StereoPair band;
  std::vector<std::string> draws;
  void Write(ByteWriter& w) const override {
    WriteExampleBand(w, band);
    WriteStrings(w, draws);
  }
};

// A training group's moments.
struct GroupUnit final : UnitResult {
  explicit GroupUnit(TrainingPartial p) : partial(std::move(p)) {}
  TrainingPartial partial;
  void Write(ByteWriter& w) const override { partial.Write(w); }
};

// A test image's statistics, [observer][class] in a row.
struct TestUnit final : UnitResult {
  std::vector<double> row;
  void Write(ByteWriter& w) const override { w.PutArray(row.data(), row.size()); }
};

struct Templates final : PhaseContext {
  explicit Templates(observer::TrainedObservers t) : trained(std::move(t)) {}
  observer::TrainedObservers trained;
};

TaskPlan DetectionPlan(const observer::ImageSplit& split, int64_t bands) {
  TaskPlan plan;
  plan.phases.push_back({"example", bands, 1, 0, false, bands, true});
  plan.phases.push_back(
      {"train", split.train, observer::kTrainingGroup, 2, false, GroupsPerRound(), false});
  plan.phases.push_back({"test", split.test, 1, 2, true, 256, true});
  plan.passes = {{"train", kExample, kTest}, {"test", kTest, kTest + 1}};
  return plan;
}

class DetectionKind final : public Task {
 public:
  std::string name() const override { return "detection"; }
  TaskPlan Plan(const Config& c) const override {
    return DetectionPlan(PlannedSplit(c), ExampleBands(c));
  }
  void Check(const Config& c) const override { StudyPipeline check(c); }
  std::unique_ptr<PointTask> Build(const Config& c, ImageData data) const override {
    return std::make_unique<DetectionPoint>(std::make_unique<StudyPipeline>(c, data));
  }
  std::unique_ptr<TaskComparisons> NewComparisons(const Config& c) const override {
    return std::make_unique<StudyComparisons>(c);
  }
  std::string TableFile() const override { return "summary.csv"; }
  std::string TableHeader(const Config& c) const override {
    std::string csv = "point,";
    for (const Sweep& s : c.sweeps()) csv += s.key + ",";
    return csv + kCsvColumns;
  }
};

}  // namespace

observer::ImageSplit PlannedSplit(const Config& c) {
  const observer::ObserverSettings settings = observer::ReadObserverSettings(c);
  try {
    return observer::SplitCounts(settings, c.GetInt("study.images_per_class"));
  } catch (const Error& e) {
    c.Fail("study.images_per_class", e.what());
  }
}

void WriteExamplePair(ByteWriter& w, const ExamplePair& example) { WriteExample(w, example); }
ExamplePair ReadExamplePair(ByteReader& r) { return ReadExample(r); }

void WriteExampleBand(ByteWriter& w, const render::StereoPair& band) {
  WriteImage(w, band.left);
  WriteImage(w, band.right);
}

render::StereoPair ReadExampleBand(ByteReader& r) {
  render::StereoPair band;
  band.left = ReadImage(r);
  band.right = ReadImage(r);
  return band;
}

void ExampleState::Fold(const StudyPipeline& pipeline, const object::ImageKey& key, int64_t band,
                        const render::StereoPair& rendered) {
  if (band == 0) frame = pipeline.ExampleFrame();
  const render::PixelWindow window = pipeline.ExampleBandWindow(band);
  for (const auto& [part, into] :
       {std::pair{&rendered.left, &frame.left}, std::pair{&rendered.right, &frame.right}}) {
    if (part->frame_width() != into->frame_width() ||
        part->frame_height() != into->frame_height() || part->x0() != window.x0 ||
        part->y0() != window.y0 || part->width() != window.width || part->height() != window.height)
      throw Error("an example band of other pixels than band " + std::to_string(band) + "'s");
    PasteWindow(*part, *into);
  }
  if (band + 1 < pipeline.example_bands()) return;
  pair = pipeline.ExampleFrom(frame, key);
  frame = {};
}

void ExampleState::Write(ByteWriter& w, int64_t done, int64_t bands) const {
  // 0: no band yet; 1: the pair as displayed; 2: the rendered frame of the bands so far.
  const uint8_t tag = done >= bands ? 1 : (done > 0 ? 2 : 0);
  w.Put<uint8_t>(tag);
  if (tag == 1) WriteExample(w, pair);
  if (tag == 2) WriteExampleBand(w, frame);
}

void ExampleState::Read(ByteReader& r, int64_t done, const StudyPipeline& pipeline) {
  const uint8_t tag = r.Get<uint8_t>();
  if (tag != (done >= pipeline.example_bands() ? 1 : (done > 0 ? 2 : 0)))
    r.Fail("an example that does not fit");
  if (tag == 1) pair = ReadExample(r);
  if (tag != 2) return;
  frame = ReadExampleBand(r);
  const render::StereoPair whole = pipeline.ExampleFrame();
  for (const auto& [image, of] :
       {std::pair{&frame.left, &whole.left}, std::pair{&frame.right, &whole.right}})
    if (image->width() != of->width() || image->height() != of->height() || image->x0() != 0 ||
        image->y0() != 0 || image->frame_width() != of->width() ||
        image->frame_height() != of->height())
      r.Fail("an example frame of another size");
}

const Task& DetectionTask() {
  static const DetectionKind kind;
  return kind;
}

DetectionPartial::DetectionPartial(const StudyPipeline& pipeline)
    : training(pipeline.NewPartial()), statistics(pipeline.NewStatistics()), pipeline_(pipeline) {}

int64_t DetectionPartial::tested() const {
  if (phase < kTest) return 0;
  return phase == kTest ? done : pipeline_.split().test;
}

void DetectionPartial::WriteBody(ByteWriter& w) const {
  const int64_t bands = pipeline_.example_bands(), shown = phase > kExample ? bands : done;
  example.Write(w, shown, bands);
  if (shown >= bands) WriteStrings(w, draws);
  training.Write(w);
  WriteStatistics(w, statistics, 0, tested());
}

void DetectionPartial::ReadBody(ByteReader& r) {
  const int64_t bands = pipeline_.example_bands(), shown = phase > kExample ? bands : done;
  example.Read(r, shown, pipeline_);
  if (shown >= bands)
    draws = ReadStrings(r, static_cast<uint64_t>(2 * pipeline_.images_per_class()));
  training.Read(r);
  const int64_t groups = phase > kTrain ? pipeline_.TrainingGroups() : (phase == kTrain ? done : 0);
  if (training.groups != groups) r.Fail("training moments that do not fit the state");
  ReadStatistics(r, statistics, 0, tested());
}

DetectionPoint::DetectionPoint(const StudyPipeline& pipeline)
    : pipeline_(pipeline), plan_(DetectionPlan(pipeline.split(), pipeline.example_bands())) {}

DetectionPoint::DetectionPoint(std::unique_ptr<StudyPipeline> pipeline)
    : owned_(std::move(pipeline)),
      pipeline_(*owned_),
      plan_(DetectionPlan(owned_->split(), owned_->example_bands())) {}

std::unique_ptr<TaskPartial> DetectionPoint::NewPartial() const {
  return std::make_unique<DetectionPartial>(pipeline_);
}

std::string DetectionPoint::ContextBytes(size_t phase, const TaskPartial& folded) const {
  STEREOBS_CHECK_EQ(phase, size_t{kTest});
  ByteWriter w;
  static_cast<const DetectionPartial&>(folded).training.moments.Write(w);
  return w.Take();
}

std::unique_ptr<PhaseContext> DetectionPoint::MakeContext(size_t phase,
                                                          std::string_view bytes) const {
  STEREOBS_CHECK_EQ(phase, size_t{kTest});
  TrainingPartial fold = pipeline_.NewPartial();
  ByteReader r(bytes, "the training moments");
  fold.moments.Read(r);
  r.ExpectEnd();
  fold.groups = pipeline_.TrainingGroups();
  return std::make_unique<Templates>(pipeline_.Train(fold));
}

std::vector<std::unique_ptr<UnitResult>> DetectionPoint::Run(size_t phase,
                                                             const PhaseContext* context,
                                                             const std::vector<int64_t>& units,
                                                             ProgressReporter* progress,
                                                             const std::atomic<bool>* stop) const {
  std::vector<std::unique_ptr<UnitResult>> out;
  auto stopped = [&] { return stop && stop->load(); };
  if (phase == kExample) {
    // The example stereo pair: image 0 of the signal-present class, full frame, a band a unit.
    std::vector<std::unique_ptr<ExampleUnit>> bands(units.size());
    ParallelFor(0, static_cast<int64_t>(units.size()), [&](int64_t k) {
      if (stopped()) return;
      auto e = std::make_unique<ExampleUnit>();
      e->band =
          pipeline_.ExampleBand(pipeline_.model(), kExampleKey, units[static_cast<size_t>(k)]);
      bands[static_cast<size_t>(k)] = std::move(e);
    });
    for (size_t k = 0; k < units.size() && !stopped(); ++k) {
      if (units[k] + 1 == pipeline_.example_bands()) bands[k]->draws = pipeline_.BackgroundDraws();
      out.push_back(std::move(bands[k]));
    }
  } else if (phase == kTrain) {
    for (TrainingPartial& p : pipeline_.TrainGroups(units, progress, stop))
      out.push_back(std::make_unique<GroupUnit>(std::move(p)));
  } else {
    STEREOBS_CHECK(context);
    const observer::TrainedObservers& trained = static_cast<const Templates*>(context)->trained;
    std::vector<TestUnit> rows(units.size());
    ParallelFor(0, static_cast<int64_t>(units.size()), [&](int64_t k) {
      if (stopped()) return;
      rows[static_cast<size_t>(k)].row =
          pipeline_.TestImage(trained, units[static_cast<size_t>(k)]);
      if (progress) progress->Add(2);
    });
    for (TestUnit& t : rows) out.push_back(std::make_unique<TestUnit>(std::move(t)));
  }
  if (stopped()) out.clear();
  return out;
}

std::unique_ptr<UnitResult> DetectionPoint::ReadUnit(size_t phase, ByteReader& r) const {
  if (phase == kExample) {
    auto e = std::make_unique<ExampleUnit>();
    e->band = ReadExampleBand(r);
    e->draws = ReadStrings(r, static_cast<uint64_t>(2 * pipeline_.images_per_class()));
    return e;
  }
  if (phase == kTrain) {
    TrainingPartial p = pipeline_.NewPartial();
    p.Read(r);
    if (p.groups != 1) r.Fail("not one group's moments");
    return std::make_unique<GroupUnit>(std::move(p));
  }
  auto t = std::make_unique<TestUnit>();
  t->row = r.GetArray<double>();
  if (t->row.size() != 2 * pipeline_.observers().size()) r.Fail("another number of observers");
  return t;
}

void DetectionPoint::Fold(size_t phase, int64_t unit, const UnitResult& result,
                          TaskPartial& partial) const {
  auto& p = static_cast<DetectionPartial&>(partial);
  if (phase == kExample) {
    const auto& e = static_cast<const ExampleUnit&>(result);
    const bool last = unit + 1 == pipeline_.example_bands();
    if (!last && !e.draws.empty()) throw Error("background draws with another example band");
    p.example.Fold(pipeline_, kExampleKey, unit, e.band);
    if (last) p.draws = e.draws;
  } else if (phase == kTrain) {
    p.training.Merge(static_cast<const GroupUnit&>(result).partial);
  } else {
    const std::vector<double>& row = static_cast<const TestUnit&>(result).row;
    for (size_t o = 0; o < p.statistics.size(); ++o)
      for (size_t h = 0; h < 2; ++h) p.statistics[o][h][static_cast<size_t>(unit)] = row[2 * o + h];
  }
}

StudyResult DetectionPoint::Result(const TaskPartial& partial) const {
  const auto& p = static_cast<const DetectionPartial&>(partial);
  STEREOBS_CHECK(p.Complete(plan_));
  return pipeline_.Finish(p.training, pipeline_.Train(p.training), p.statistics, p.draws);
}

std::unique_ptr<PointRecord> DetectionPoint::Finish(const TaskPartial& partial) const {
  return std::make_unique<DetectionRecord>(
      Result(partial), static_cast<const DetectionPartial&>(partial).example.pair);
}

void DetectionPoint::CheckMemory(int threads, uint64_t extra) const {
  pipeline_.CheckMemory(threads, extra);
}

void DetectionRecord::Check() const { CheckFinite(result_); }

std::string DetectionRecord::ConsoleTable(const SweepPoint& point) const {
  return FormatPointTable(point, result_);
}

std::string DetectionRecord::Warning(const SweepPoint& point) const {
  return PointWarning(point, result_);
}

std::vector<std::string> DetectionRecord::TableRows(size_t index, const SweepPoint& point) const {
  std::vector<std::string> rows;
  const std::string label = PointLabel(point);
  for (const ObserverResult& r : result_.observers) {
    std::string row = std::to_string(index);
    for (const auto& [key, value] : point) {
      row += ',';
      row += CsvNumber(value);
    }
    row += ",\"" + label + "\"," + r.spec.name + "," + std::to_string(r.dimension);
    for (double v : {r.snr.snr, r.snr.snr_corrected, r.snr.ci_low, r.snr.ci_high,
                     r.held_out.estimate, r.held_out.ci_low, r.held_out.ci_high, r.auc.auc,
                     r.auc.ci_low, r.auc.ci_high, r.auc_from_snr}) {
      row += ',';
      row += CsvNumber(v);
    }
    row += std::string(",") + CorrectionName(r.snr_correction) + ",";
    if (r.efficiency_ideal) row += CsvNumber(*r.efficiency_ideal);
    row += ',';
    if (r.efficiency_held_out) row += CsvNumber(*r.efficiency_held_out);
    row += '\n';
    rows.push_back(std::move(row));
  }
  return rows;
}

nlohmann::json DetectionRecord::Write(const fs::path& dir, const std::string& name, size_t index,
                                      const SweepPoint& point, const Config& config) const {
  const fs::path pdir = dir / name;
  const std::string label = PointLabel(point);
  const std::string units = example_.units;

  const int64_t roi = result_.roi[0].size;
  auto as_images = [&](const Eigen::VectorXd& v, const std::string& file) {
    // Both ROIs' pixels, left then right, as a (2, roi, roi) array; one eye's as (roi, roi).
    const std::vector<double> values(v.data(), v.data() + v.size());
    std::vector<int64_t> shape = {roi, roi};
    if (v.size() == 2 * roi * roi) shape.insert(shape.begin(), 2);
    io::WriteNpy((dir / file).string(), values, shape);
    return file;
  };
  const int64_t cube = config.GetInt("observer.volume_roi_size");
  auto input_images = [&](const ObserverResult& r, const Eigen::VectorXd& v,
                          const std::string& file) {
    if (r.spec.view != observer::View::kVolume) return as_images(v, file);
    const std::vector<double> values(v.data(), v.data() + v.size());
    io::WriteNpy((dir / file).string(), values, {cube, cube, cube});  // [z][y][x]
    return file;
  };
  const std::string mean_signal =
      as_images(result_.diagnostics.mean_signal, name + "/mean_signal.npy");
  nlohmann::json observers = nlohmann::json::array();
  for (const ObserverResult& r : result_.observers) {
    const std::string file = FileName(r.spec.name);
    const std::string absent = name + "/statistics_" + file + "_absent.npy";
    const std::string present = name + "/statistics_" + file + "_present.npy";
    io::WriteNpy((dir / absent).string(), r.statistics[0],
                 {static_cast<int64_t>(r.statistics[0].size())});
    io::WriteNpy((dir / present).string(), r.statistics[1],
                 {static_cast<int64_t>(r.statistics[1].size())});
    observers.push_back(ObserverJson(r));
    observers.back()["statistics"] = {{"absent", absent}, {"present", present}};
    // The template on its input, as images of pixels or a cube of voxels (the Hotelling
    // observer's features are its input: its template is the same numbers).
    observers.back()["template"] =
        input_images(r, r.input_template, name + "/template_" + file + ".npy");
    if (!r.channels.empty()) {
      // The shape the observer's kind gives (ObserverKind::ProfileShape), from what it reads,
      // not from the row count (a cube of 4^3 voxels has as many rows as an 8 x 8 region); the
      // binocular CHO's as (2, J D, roi, roi), left eye's then right eye's.
      const int64_t rows = r.channels[0].rows(), j = r.channels[0].cols();
      std::vector<int64_t> shape = r.spec.kind->ProfileShape(r.spec.view, j, roi, cube);
      int64_t per_channel = 1;
      for (size_t k = 1; k < shape.size(); ++k) per_channel *= shape[k];
      STEREOBS_CHECK_EQ(per_channel, rows);
      if (r.channels.size() == 2) shape.insert(shape.begin(), 2);
      std::vector<double> values;
      for (const Eigen::MatrixXd& m : r.channels)
        for (int64_t c = 0; c < m.cols(); ++c)
          values.insert(values.end(), m.col(c).data(), m.col(c).data() + m.rows());
      const std::string channels = name + "/channels_" + file + ".npy";
      io::WriteNpy((dir / channels).string(), values, shape);
      observers.back()["channels"] = channels;
    }
  }
  WriteTestStatistics(pdir, index, label, result_);
  const Diagnostics& d = result_.diagnostics;
  WriteMatrix(pdir / "covariance_left.npy", pdir / "covariance_left.png", d.left_covariance);
  WriteMatrix(pdir / "covariance_stereo.npy", pdir / "covariance_stereo.png", d.stereo_covariance);
  io::WriteStereoPngs((pdir / "example_").string(), example_.shown.left, example_.shown.right,
                      example_.png_scale, example_.png_offset);
  nlohmann::json entry = {
      {"roi",
       {{"left", {result_.roi[0].x0, result_.roi[0].y0, result_.roi[0].size}},
        {"right", {result_.roi[1].x0, result_.roi[1].y0, result_.roi[1].size}}}},
      {"signal_pixel",
       {{"left", {result_.signal_pixel_x[0], result_.signal_pixel_y[0]}},
        {"right", {result_.signal_pixel_x[1], result_.signal_pixel_y[1]}}}},
      {"observers", observers},
      {"diagnostics",
       {{"volume_mean", d.volume_mean},
        {"volume_variance", d.volume_variance},
        {"volume_units", "gray level"},
        {"pixel_mean", d.pixel_mean},
        {"pixel_variance", d.pixel_variance},
        {"pixel_units", units},
        {"covariance_left", name + "/covariance_left.npy"},
        {"covariance_stereo", name + "/covariance_stereo.npy"},
        {"mean_signal", mean_signal},
        {"clipped_voxels", d.clipped_voxels},
        {"counted_voxels", d.counted_voxels},
        {"clipped_fraction", ClippedFraction(d)},
        {"clamped_pixels", d.clamped_pixels},
        {"shown_pixels", d.shown_pixels}}},
      {"example",
       {{"left", name + "/example_left.png"},
        {"right", name + "/example_right.png"},
        {"side_by_side_cross", name + "/example_side_by_side_cross.png"},
        {"side_by_side_parallel", name + "/example_side_by_side_parallel.png"},
        {"anaglyph", name + "/example_anaglyph.png"},
        {"png_scale", example_.png_scale},
        {"units", units}}}};
  if (!result_.background_draws.empty()) {
    std::string csv = "class,index,draw\n";
    for (const std::string& line : result_.background_draws) csv += line + "\n";
    io::WriteTextFile((pdir / "backgrounds.csv").string(), csv);
    entry["background_draws"] = name + "/backgrounds.csv";
  }
  entry["test_statistics"] = {{"csv", name + "/test_statistics.csv"},
                              {"imrmc", name + "/test_statistics.imrmc"}};
  return entry;
}

}  // namespace stereobs::study
