// The compiled part of the Python module `stereobs`: each stage on numpy arrays, and the whole
// study. The Python part (stereobs/__init__.py) gives it its documented interface; this file
// only converts between numpy and the library and releases the GIL while the library works.
//
// Arrays come out without copies: the library's buffer is moved into a capsule that numpy owns.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <optional>
#include <thread>

#include "stereobs/core/error.h"
#include "stereobs/core/memory.h"
#include "stereobs/core/parallel.h"
#include "stereobs/core/progress.h"
#include "stereobs/display/display_config.h"
#include "stereobs/io/config_json.h"
#include "stereobs/io/output_directory.h"
#include "stereobs/io/render_metadata.h"
#include "stereobs/object/object_config.h"
#include "stereobs/observer/observer_config.h"
#include "stereobs/observer/training.h"
#include "stereobs/render/render_config.h"
#include "stereobs/stats/comparison.h"
#include "stereobs/stats/snr.h"
#include "stereobs/study/estimation.h"
#include "stereobs/study/pipeline.h"
#include "stereobs/study/results.h"
#include "stereobs/study/run.h"
#include "stereobs/study/study_config.h"

namespace py = pybind11;

namespace stereobs::python {
namespace {

object::Hypothesis ParseClass(const std::string& name) {
  if (name == "present") return object::Hypothesis::kPresent;
  if (name == "absent") return object::Hypothesis::kAbsent;
  throw Error("cls must be \"present\" or \"absent\", got \"" + name + "\"");
}

object::ImageKey KeyOf(const std::string& cls, int64_t index) {
  if (index < 0 || index > int64_t{0xffffffff})
    throw Error("index must be in [0, 2^32), got " + std::to_string(index));
  return {ParseClass(cls), static_cast<uint32_t>(index)};
}

// A numpy array over `data` of `owner`, which the array keeps alive and frees.
template <typename T, typename Owner>
py::array Adopt(Owner&& owner, std::vector<py::ssize_t> shape, const T* (*data)(const Owner&)) {
  auto* held = new Owner(std::forward<Owner>(owner));
  py::capsule free(held, [](void* p) { delete static_cast<Owner*>(p); });
  return py::array_t<T>(shape, data(*held), free);
}

py::array ImageArray(Image<float> image) {
  const std::vector<py::ssize_t> shape{image.height(), image.width()};
  return Adopt<float>(
      std::move(image), shape, +[](const Image<float>& i) { return i.data(); });
}

template <typename T>
py::array GridArray(Grid3<T> grid) {
  const Extent3 e = grid.extent();
  return Adopt<T>(
      std::move(grid), {e.nz, e.ny, e.nx}, +[](const Grid3<T>& g) { return g.data(); });
}

py::array VolumeArray(object::Volume volume) {
  return std::visit([](auto& g) { return GridArray(std::move(g)); }, volume);
}

py::array VectorArray(const Eigen::VectorXd& v) {
  py::array_t<double> a(v.size());
  std::copy(v.data(), v.data() + v.size(), a.mutable_data());
  return a;
}

// A C-contiguous (z, y, x) uint8 or float32 array as a volume (one copy, into the grid).
object::Volume VolumeFromArray(const py::array& array) {
  if (array.ndim() != 3) throw Error("a volume is a 3-D array (z, y, x)");
  const Extent3 e{array.shape(2), array.shape(1), array.shape(0)};
  if (e.Count() == 0) throw Error("the volume has no voxels");
  auto copy = [&](auto tag) -> object::Volume {
    using T = decltype(tag);
    const auto a = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(array);
    Grid3<T> g(e);
    std::copy(a.data(), a.data() + e.Count(), g.data());
    return g;
  };
  if (py::isinstance<py::array_t<uint8_t>>(array)) return copy(uint8_t{});
  if (py::isinstance<py::array_t<float>>(array) || py::isinstance<py::array_t<double>>(array)) {
    object::Volume v = copy(float{});
    for (int64_t n = 0; n < e.Count(); ++n)
      if (!std::isfinite(std::get<Grid3<float>>(v)[n]) ||
          std::fabs(std::get<Grid3<float>>(v)[n]) > kMaxGrayLevel)
        throw Error(
            "the volume holds NaN, infinity or a value beyond 1e15 in magnitude (which "
            "a render cannot keep finite) at voxel (" +
            std::to_string(n % e.nx) + ", " + std::to_string(n / e.nx % e.ny) + ", " +
            std::to_string(n / (e.nx * e.ny)) + ")");
    return v;
  }
  throw Error("a volume's voxels are uint8 or float32 (float64 is converted to float32)");
}

Image<float> ImageFromArray(const py::array& array, const char* name) {
  if (array.ndim() != 2) throw Error(std::string(name) + " is a 2-D array (height, width)");
  if (array.size() == 0) throw Error(std::string(name) + " has no pixels");
  const auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(array);
  Image<float> image(a.shape(1), a.shape(0));
  std::copy(a.data(), a.data() + image.size(), image.data());
  for (int64_t n = 0; n < image.size(); ++n)
    if (!std::isfinite(image.data()[n]))
      throw Error(std::string(name) + " holds NaN or infinity at pixel (" +
                  std::to_string(n % image.width()) + ", " + std::to_string(n / image.width()) +
                  ")");
  return image;
}

// Rows of a 2-D (or higher, flattened per row) float64 array, one image per row.
Eigen::MatrixXd RowsOf(const py::array& array, const char* name) {
  if (array.ndim() < 2) throw Error(std::string(name) + " needs one row per image: (images, ...)");
  if (array.shape(0) == 0 || array.size() == 0)
    throw Error(std::string(name) + " is empty: it needs at least one image of at least one pixel");
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(array);
  const int64_t rows = a.shape(0), cols = a.size() / std::max<int64_t>(rows, 1);
  Eigen::MatrixXd m(rows, cols);
  for (int64_t i = 0; i < rows; ++i)
    for (int64_t j = 0; j < cols; ++j) m(i, j) = a.data()[i * cols + j];
  for (int64_t n = 0; n < m.size(); ++n)
    if (!std::isfinite(m.data()[n])) throw Error(std::string(name) + " holds NaN or infinity");
  return m;
}

py::object JsonToPython(const nlohmann::json& doc) {
  return py::module_::import("json").attr("loads")(doc.dump());
}

// Trains one observer on rows of its inputs and tests it with the library's training
// (observer::TrainObserver, ScoreObserver, ResultOf), as the study does on the same inputs:
// `features` maps an input row to the observer's features (the set's own map), the training
// rows are grouped as the study groups its images, and the internal noise of test row i is draw
// `draw` of image (class, first_test + i)'s stream.
py::dict Evaluate(const observer::ObserverSpec& spec, const observer::FeatureMaps& maps,
                  observer::ObserverSettings settings,
                  const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& features,
                  const py::array& train_absent, const py::array& train_present,
                  const py::array& test_absent, const py::array& test_present, double confidence,
                  double internal_noise, uint64_t seed, int64_t first_test, size_t draw) {
  if (!(confidence > 0 && confidence < 1)) throw Error("confidence must be in (0, 1)");
  if (!(internal_noise >= 0)) throw Error("internal_noise must be at least 0");
  settings.internal_noise = internal_noise;
  const std::array<Eigen::MatrixXd, 4> in{
      RowsOf(train_absent, "train_absent"), RowsOf(train_present, "train_present"),
      RowsOf(test_absent, "test_absent"), RowsOf(test_present, "test_present")};
  for (const auto& m : in)
    if (m.cols() != in[0].cols()) throw Error("every input array needs the same pixels per image");
  observer::ObserverResult result;
  {
    py::gil_scoped_release release;
    auto featured = [&](const Eigen::MatrixXd& rows) {
      Eigen::MatrixXd f;
      for (int64_t i = 0; i < rows.rows(); ++i) {
        const Eigen::VectorXd x = features(rows.row(i).transpose());
        if (i == 0) f.resize(rows.rows(), x.size());
        f.row(i) = x.transpose();
      }
      return f;
    };
    const observer::TrainedObserver t =
        observer::TrainObserver(spec, maps, settings, observer::GroupedMoments(featured(in[0])),
                                observer::GroupedMoments(featured(in[1])));
    std::array<std::vector<double>, 2> statistics;
    for (size_t h = 0; h < 2; ++h) {
      const Eigen::MatrixXd f = featured(in[2 + h]);
      for (int64_t i = 0; i < f.rows(); ++i)
        statistics[h].push_back(observer::ScoreObserver(
            t, f.row(i).transpose(), seed,
            {static_cast<object::Hypothesis>(h), static_cast<uint32_t>(first_test + i)}, draw));
    }
    result = observer::ResultOf(spec, t.trained, t.covariance, t.train, std::move(statistics),
                                confidence);
  }
  py::dict out = JsonToPython(study::ObserverJson(result));
  out["template"] = VectorArray(result.template_w);
  out["statistics"] = py::dict(py::arg("absent") = py::array(py::cast(result.statistics[0])),
                               py::arg("present") = py::array(py::cast(result.statistics[1])));
  return out;
}

// Runs a whole study into `out`; returns results.json's path. Ctrl-C (or any signal Python
// turns into an exception) stops it after the image in progress and saves what is finished.
std::string Run(const Config& config, const std::string& out, bool force, int threads,
                const py::object& progress) {
  if (threads < 0)
    throw Error("threads must be 0 (every core) or more, got " + std::to_string(threads));
  std::optional<ThreadLimit> limit;
  limit.emplace(threads);
  int64_t images = 0;
  {
    py::gil_scoped_release release;
    images = study::CheckStudy(config, limit->threads());
  }
  io::OutputDirectory dir = io::OutputDirectory::Open(out, force);
  study::StudyResults results(dir.path(), config, limit->threads());
  results.Save(false);
  ProgressReporter reporter(images, "study");
  std::atomic<bool> stop{false}, finished{false};
  std::exception_ptr failure;
  bool complete = false;
  std::thread worker([&] {
    try {
      complete = study::RunStudyPoints(config, &results, &reporter, &stop);
    } catch (...) {
      failure = std::current_exception();
    }
    finished = true;
  });
  std::optional<py::error_already_set> interrupted;
  while (!finished) {
    {
      py::gil_scoped_release release;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    try {
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (!progress.is_none()) progress(reporter.done(), reporter.total());
    } catch (py::error_already_set& e) {
      interrupted.emplace(std::move(e));
      stop = true;
      py::gil_scoped_release release;
      worker.join();
      break;
    }
  }
  if (worker.joinable()) {
    py::gil_scoped_release release;
    worker.join();
  }
  if (failure) std::rethrow_exception(failure);
  if (interrupted) {
    results.Save(false, "KeyboardInterrupt");
    throw *interrupted;
  }
  if (!complete) throw Error("the study stopped before it finished");
  results.Save(true);
  dir.Commit();
  if (!progress.is_none()) progress(reporter.done(), reporter.total());
  return (dir.final_path() / "results.json").string();
}

}  // namespace

PYBIND11_MODULE(_stereobs, m) {
  m.doc() = "stereobs: computational observers for stereoscopic displays (compiled part)";
  py::register_exception<Error>(m, "Error", PyExc_ValueError);
  m.attr("version") = STEREOBS_VERSION;
  m.attr("source_dir") = STEREOBS_SOURCE_DIR;

  py::class_<Config>(m, "Config")
      .def(py::init([] { return Config(study::StudySchema()); }))
      .def("merge_file", &Config::MergeFile)
      .def("merge_string", &Config::MergeString, py::arg("toml"), py::arg("source_name"),
           py::arg("base_directory") = "")
      .def("set", [](Config& c, const std::string& a) { c.Set(a); })
      .def("to_toml", &Config::ToToml)
      .def("to_json", [](const Config& c) { return io::ConfigToJson(c).dump(); })
      .def("sweeps",
           [](const Config& c) {
             std::vector<std::pair<std::string, std::vector<double>>> s;
             for (const Sweep& w : c.sweeps()) s.emplace_back(w.key, w.values);
             return s;
           })
      .def("check", [](const Config& c) {
        py::gil_scoped_release release;
        study::CheckConfig(c);
      });

  m.def("volume", [](const Config& c, const std::string& cls, int64_t index) {
    const object::ImageKey key = KeyOf(cls, index);
    object::Volume v;
    {
      py::gil_scoped_release release;
      const object::ObjectModel model = object::CreateObjectModel(c, study::ReadRandomness(c));
      RequireMemory(2 * model.PeakBytes(), "generating one volume", "choose a smaller volume.size");
      v = model.Generate(key);
    }
    return VolumeArray(std::move(v));
  });

  m.def("render", [](const Config& c, const std::optional<py::array>& given, const std::string& cls,
                     int64_t index) {
    const object::ImageKey key = KeyOf(cls, index);
    std::optional<object::Volume> user;
    if (given) user = VolumeFromArray(*given);
    render::StereoPair pair;
    nlohmann::json meta;
    {
      py::gil_scoped_release release;
      std::optional<object::ObjectModel> model;
      if (!user) model.emplace(object::CreateObjectModel(c, study::ReadRandomness(c)));
      const Extent3 extent = user ? object::ExtentOf(*user) : model->extent();
      const render::RenderSetup setup = render::CreateRenderSetup(c, extent);
      RequireMemory((model ? model->PeakBytes() : 0) +
                        render::WholePairBytes(setup, extent,
                                               !user ? model->voxel_type()
                                               : std::holds_alternative<Grid3<uint8_t>>(*user)
                                                   ? object::VoxelType::kUint8
                                                   : object::VoxelType::kFloat32),
                    "rendering one stereo pair", "lower volume.size or camera.width/height");
      render::RenderCounters counters;
      pair = setup.caster.RenderStereo(user ? *user : model->Generate(key), setup.rig, &counters);
      meta = io::RenderMetadata(setup, counters);
      if (model && model->signal())
        meta["signal"] = io::SignalMetadata(*model->signal(), extent, setup.rig, key);
      meta["volume"] = {{"shape", {extent.nz, extent.ny, extent.nx}},
                        {"source", user ? "array" : "generated"}};
    }
    return py::make_tuple(ImageArray(std::move(pair.left)), ImageArray(std::move(pair.right)),
                          JsonToPython(meta));
  });

  m.def("display", [](const Config& c, const py::array& left, const py::array& right,
                      const std::string& cls, int64_t index) {
    const object::ImageKey key = KeyOf(cls, index);
    render::StereoPair pair{ImageFromArray(left, "left"), ImageFromArray(right, "right")};
    if (pair.left.width() != pair.right.width() || pair.left.height() != pair.right.height())
      throw Error("left and right must have the same shape");
    std::string units;
    {
      py::gil_scoped_release release;
      const display::DisplayModel d = display::CreateDisplayModel(c, study::ReadRandomness(c).seed);
      pair = d.Apply(pair, key);
      units = d.Units();
    }
    return py::make_tuple(ImageArray(std::move(pair.left)), ImageArray(std::move(pair.right)),
                          units);
  });

  // The inputs of images `indices` of class `cls`, stacked: (n, roi, roi) per eye and
  // (n, cube, cube, cube) for the volume.
  m.def("inputs", [](const Config& c, const std::string& cls, const std::vector<int64_t>& indices) {
    std::vector<object::ImageKey> keys;
    for (int64_t i : indices) keys.push_back(KeyOf(cls, i));
    const auto n = static_cast<py::ssize_t>(keys.size());
    std::vector<observer::ObserverInputs> in(keys.size());
    int64_t roi = 0, cube = 0;
    {
      py::gil_scoped_release release;
      const study::StudyPipeline pipeline(c);
      ParallelFor(0, n, [&](int64_t i) { in[i] = pipeline.Inputs(keys[i]); });
      roi = pipeline.observers().settings().roi_size;
      cube =
          pipeline.observers().NeedsVolume() ? pipeline.observers().settings().volume_roi_size : 0;
    }
    auto stack = [&](auto member, std::vector<py::ssize_t> shape) {
      py::array_t<double> a(shape);
      double* p = a.mutable_data();
      for (const observer::ObserverInputs& x : in) {
        const Eigen::VectorXd& v = x.*member;
        p = std::copy(v.data(), v.data() + v.size(), p);
      }
      return a;
    };
    py::dict out;
    out["left"] = stack(&observer::ObserverInputs::left, {n, roi, roi});
    out["right"] = stack(&observer::ObserverInputs::right, {n, roi, roi});
    if (cube > 0) out["volume"] = stack(&observer::ObserverInputs::volume, {n, cube, cube, cube});
    return out;
  });

  m.def("hotelling", [](const py::array& ta, const py::array& tp, const py::array& sa,
                        const py::array& sp, double confidence) {
    // The Hotelling observer of the rows themselves: its features are its input.
    return Evaluate(
        observer::ParseObserver("hotelling:stereo"), {}, {},
        [](const Eigen::VectorXd& x) { return x; }, ta, tp, sa, sp, confidence, 0, 0, 0, 0);
  });

  // The CHO `name` ("cho:stereo" or "cho:left") of the configuration's observer set, at its
  // place in observer.list (or `position`), on rows of its input.
  m.def("cho", [](const Config& c, const std::string& name, const py::array& ta,
                  const py::array& tp, const py::array& sa, const py::array& sp, double confidence,
                  double internal_noise, uint64_t seed, int64_t first_test, size_t position) {
    const observer::ObserverSet set = observer::CreateObserverSet(c, seed);
    size_t o = 0;
    while (o < set.size() && set.spec(o).name != name) ++o;
    if (o == set.size()) throw Error("cho(): '" + name + "' is not in observer.list");
    const bool stereo = set.spec(o).view == observer::View::kStereo;
    const int64_t pixels = set.settings().roi_size * set.settings().roi_size;
    if (RowsOf(ta, "train_absent").cols() != (stereo ? 2 : 1) * pixels)
      throw Error(
          "cho() needs regions of observer.roi_size = " + std::to_string(set.settings().roi_size) +
          ": (images, size, size) for one eye, or (images, 2, size, size) for the pair");
    return Evaluate(
        set.spec(o), set.maps(), set.settings(),
        [&](const Eigen::VectorXd& x) {
          observer::ObserverInputs in;
          in.left = x.head(pixels);
          if (stereo) in.right = x.tail(pixels);
          return set.Features(o, in);
        },
        ta, tp, sa, sp, confidence, internal_noise, seed, first_test, position);
  });

  // SNR and AUC, with intervals, of any decision variable: the user's own statistics or a
  // reader's ratings, as the study computes them from its observers' test statistics.
  m.def("score", [](const std::vector<double>& absent, const std::vector<double>& present,
                    double confidence) {
    if (absent.size() < 2 || present.size() < 2)
      throw Error("score() needs at least 2 values of each class, got " +
                  std::to_string(absent.size()) + " absent and " + std::to_string(present.size()) +
                  " present");
    for (const std::vector<double>* v : {&absent, &present})
      for (double x : *v)
        if (!std::isfinite(x)) throw Error("score(): a value is NaN or infinite");
    if (!(confidence > 0 && confidence < 1)) throw Error("score(): confidence must lie in (0, 1)");
    const stats::AucEstimate auc = stats::EstimateAuc(present, absent, confidence);
    const stats::Difference snr = stats::HeldOutSnr({&present, &absent}, confidence);
    py::dict out;
    out["snr"] = py::dict(py::arg("value") = snr.estimate,
                          py::arg("ci") = py::make_tuple(snr.ci_low, snr.ci_high),
                          py::arg("standard_error") = snr.standard_error);
    out["auc"] = py::dict(py::arg("value") = auc.auc,
                          py::arg("ci") = py::make_tuple(auc.ci_low, auc.ci_high),
                          py::arg("standard_error") = std::sqrt(auc.variance));
    out["auc_from_snr"] = stats::AucFromSnr(stats::StatisticSnr(present, absent));
    out["confidence"] = confidence;
    out["n"] = py::dict(py::arg("absent") = absent.size(), py::arg("present") = present.size());
    return out;
  });

  m.def("run", &Run);
}

}  // namespace stereobs::python
