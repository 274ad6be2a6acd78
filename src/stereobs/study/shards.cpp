#include "stereobs/study/shards.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <optional>

#include "stereobs/core/error.h"
#include "stereobs/core/files.h"
#include "stereobs/core/memory.h"
#include "stereobs/io/atomic_file.h"
#include "stereobs/io/config_json.h"
#include "stereobs/study/checkpoint.h"
#include "stereobs/study/study_config.h"

namespace stereobs::study {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using Pass = ShardSpec::Pass;

constexpr const char* kManifest = "shard.json";

std::string Identity(const std::string& config_toml) {
  return std::string("stereobs shard 1\n") + STEREOBS_VERSION + "\n" + config_toml;
}

std::string QuotedPath(const fs::path& p) {
  std::string s = "'";
  s += p.string();
  s += '\'';
  return s;
}

std::string PointFile(size_t k, const char* extension) {
  char name[40];
  std::snprintf(name, sizeof name, "point-%03zu.%s", k, extension);
  return name;
}

// Whether the shard works on point k: by points, the points k mod N = K - 1; else all.
bool Runs(const ShardSpec& s, size_t k) {
  return s.pass != Pass::kPoints || static_cast<int>(k % s.count) == s.index - 1;
}

// Shard K's part [begin, end) of `total` things.
std::pair<int64_t, int64_t> PartOf(int64_t total, const ShardSpec& s) {
  return {total * (s.index - 1) / s.count, total * s.index / s.count};
}

struct Manifest {
  fs::path dir;
  ShardSpec spec;
  bool complete = false;
  std::string version, config_toml;
  std::map<size_t, std::string> failed;
  std::map<size_t, double> seconds;  // of each finished point
};

void WriteManifest(const fs::path& dir, const Manifest& m) {
  nlohmann::json failed = nlohmann::json::array(), done = nlohmann::json::array();
  for (const auto& [k, error] : m.failed) failed.push_back({{"index", k}, {"error", error}});
  for (const auto& [k, s] : m.seconds) done.push_back({{"index", k}, {"seconds", s}});
  const nlohmann::json doc = {
      {"kind", "stereobs shard"},      {"software", {{"name", "stereobs"}, {"version", m.version}}},
      {"shard", m.spec.index},         {"shards", m.spec.count},
      {"pass", PassName(m.spec.pass)}, {"complete", m.complete},
      {"finished_points", done},       {"failed_points", failed},
      {"config_toml", m.config_toml}};
  io::WriteTextFile((dir / kManifest).string(), doc.dump(2) + "\n");
}

Manifest ReadManifest(const std::string& dir) {
  const fs::path path = fs::path(dir) / kManifest;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error("shard '" + dir + "' is not a directory");
  if (!fs::exists(fs::symlink_status(path, ec)))
    throw Error("'" + dir + "' is not a shard (it has no " + kManifest +
                "); run 'stereobs run --shard K/N --out " + dir + "' first");
  Manifest m;
  m.dir = dir;
  try {
    const nlohmann::json doc =
        nlohmann::json::parse(ReadRegularFile(path.string(), "shard manifest", kMaxTextFileBytes));
    if (doc.value("kind", "") != "stereobs shard")
      throw Error("'" + path.string() + "' is not a stereobs shard manifest");
    m.version = doc.at("software").at("version").get<std::string>();
    const std::string shard = std::to_string(doc.at("shard").get<int>()) + "/" +
                              std::to_string(doc.at("shards").get<int>()),
                      pass = doc.at("pass").get<std::string>();
    try {
      m.spec = ParseShard(shard, pass);
    } catch (const Error&) {
      throw Error("'" + path.string() + "' is not a valid shard manifest: its shard " + shard +
                  " (pass \"" + pass + "\") is not K/N with 1 <= K <= N and a pass of points, " +
                  "train or test; run the shard again");
    }
    m.complete = doc.at("complete").get<bool>();
    m.config_toml = doc.at("config_toml").get<std::string>();
    for (const auto& f : doc.at("failed_points"))
      m.failed[f.at("index").get<size_t>()] = f.at("error").get<std::string>();
    for (const auto& f : doc.at("finished_points"))
      m.seconds[f.at("index").get<size_t>()] = f.at("seconds").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw Error("'" + path.string() + "' is not a valid shard manifest: " +
                io::JsonErrorInWords(e) + "; run the shard again");
  }
  return m;
}

std::string Describe(const Manifest& m) {
  return "shard '" + m.dir.string() + "' (" + std::to_string(m.spec.index) + "/" +
         std::to_string(m.spec.count) + ", pass " + PassName(m.spec.pass) + ")";
}

// Checks that `shards` are the N complete shards of one study and of `pass`, of this version
// of stereobs; returns them ordered by shard number.
std::vector<Manifest> CheckShardSet(std::vector<Manifest> shards, const std::vector<Pass>& passes,
                                    const std::string& what) {
  if (shards.empty()) throw Error("no " + what + " given");
  const Manifest& first = shards.front();
  for (const Manifest& m : shards) {
    if (std::find(passes.begin(), passes.end(), m.spec.pass) == passes.end())
      throw Error(Describe(m) + " is not one of the " + what);
    if (m.version != STEREOBS_VERSION)
      throw Error(Describe(m) + " was made by stereobs " + m.version + ", this is stereobs " +
                  STEREOBS_VERSION + "; rerun it with this version");
    if (m.config_toml != first.config_toml)
      throw Error(Describe(m) + " ran another configuration than " + Describe(first));
    if (m.spec.count != first.spec.count || m.spec.pass != first.spec.pass)
      throw Error(Describe(m) + " does not belong with " + Describe(first));
    if (!m.complete) throw Error(Describe(m) + " is incomplete (it was stopped); run it again");
  }
  std::sort(shards.begin(), shards.end(),
            [](const Manifest& a, const Manifest& b) { return a.spec.index < b.spec.index; });
  std::string missing;
  for (int k = 1, at = 0; k <= first.spec.count; ++k) {
    int copies = 0;
    while (at < static_cast<int>(shards.size()) && shards[static_cast<size_t>(at)].spec.index == k)
      ++copies, ++at;
    if (copies > 1)
      throw Error("shard " + std::to_string(k) + "/" + std::to_string(first.spec.count) +
                  " is given more than once");
    if (copies == 0) {
      if (!missing.empty()) missing += ", ";
      missing += std::to_string(k);
    }
  }
  if (!missing.empty())
    throw Error("the " + what + " are incomplete: of " + std::to_string(first.spec.count) +
                ", shard(s) " + missing + " missing");
  return shards;
}

// A shard's file of point k (checked to exist, read when `read`).
std::string ReadPointFile(const Manifest& m, size_t k, const char* extension, bool read = true) {
  const fs::path path = m.dir / PointFile(k, extension);
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(path, ec)))
    throw Error(Describe(m) + " lacks '" + path.filename().string() + "' of point " +
                std::to_string(k));
  return read ? ReadBinaryFile(path, "shard file") : std::string();
}

// A point's training groups from every training shard, folded in index order.
// Reads a file piece by piece into a buffer kept between pieces: a training shard's file is
// hundreds of MiB, one group's moments at a time.
class PieceReader {
 public:
  PieceReader(const fs::path& path, std::string what)
      : left_(RequireRegularFile(path.string(), "shard file")),
        in_(path, std::ios::binary),
        what_(std::move(what)) {
    if (!in_) throw Error("cannot read " + what_);
  }
  // The next piece, checked against its checksum, valid until the next call.
  std::string_view Next() {
    uint64_t n = 0, sum = 0;
    Read(&n, sizeof n);
    if (n > left_) Fail("a piece longer than the bytes left");
    RequireMemory(n, what_, "free memory");
    buffer_.resize(n);
    Read(buffer_.data(), n);
    Read(&sum, sizeof sum);
    if (Checksum64(buffer_) != sum) Fail("a piece's checksum does not match its contents");
    return buffer_;
  }
  void ExpectEnd() {
    if (in_.peek() != std::char_traits<char>::eof()) Fail("more bytes than expected");
  }
  [[noreturn]] void Fail(const std::string& why) const {
    throw Error(what_ + " is damaged or from another version of stereobs: " + why);
  }
  const std::string& what() const { return what_; }

 private:
  void Read(void* to, uint64_t n) {
    if (n > left_) Fail("it ends early");
    in_.read(static_cast<char*>(to), static_cast<std::streamsize>(n));
    if (static_cast<uint64_t>(in_.gcount()) != n) Fail("it ends early");
    left_ -= n;
  }
  uint64_t left_;  // the file's bytes not yet read
  std::ifstream in_;
  std::string what_;
  std::string buffer_;
};

// Writes `w`'s bytes as one piece: its length, the bytes and their checksum.
void WritePiece(io::AtomicFile& file, const ByteWriter& w) {
  const uint64_t n = w.bytes().size(), sum = Checksum64(w.bytes());
  file.Write(&n, sizeof n);
  file.Write(w.bytes());
  file.Write(&sum, sizeof sum);
}

// A point's training groups from every training shard, folded in index order.
TrainingPartial FoldTraining(const std::vector<Manifest>& training, size_t k,
                             const StudyPipeline& pipeline) {
  TrainingPartial total = pipeline.NewPartial(), scratch = pipeline.NewPartial();
  for (const Manifest& m : training) {
    if (auto f = m.failed.find(k); f != m.failed.end()) throw Error(f->second);
    const fs::path path = m.dir / PointFile(k, "train");
    ReadPointFile(m, k, "train", /*read=*/false);
    PieceReader file(path, QuotedPath(path));
    ByteReader r(file.Next(), file.what());
    if (r.GetString() != Identity(m.config_toml) || r.Get<uint64_t>() != k)
      r.Fail("it is not this shard's point " + std::to_string(k));
    const int64_t g0 = r.Get<int64_t>(), g1 = r.Get<int64_t>();
    if (g0 != total.groups || g1 < g0 || g1 > pipeline.TrainingGroups())
      r.Fail("its training groups do not follow the previous shard's");
    for (int64_t g = g0; g < g1; ++g) {
      ByteReader group(file.Next(), file.what());
      scratch.Read(group);
      group.ExpectEnd();
      if (scratch.groups != 1) file.Fail("not one group's moments");
      total.Merge(scratch);
    }
    file.ExpectEnd();
  }
  if (total.groups != pipeline.TrainingGroups()) throw Error("the training shards miss groups");
  return total;
}

// A state file: the point's whole training fold and the statistics of test images [t0, t1).
void WriteState(const fs::path& dir, const std::string& identity, size_t k,
                const TrainingPartial& training, const observer::Statistics& statistics, int64_t t0,
                int64_t t1) {
  ByteWriter w;
  w.PutString(identity);
  w.Put<uint64_t>(k);
  w.Put<int64_t>(t0);
  w.Put<int64_t>(t1);
  training.Write(w);
  WriteStatistics(w, statistics, t0, t1);
  io::AtomicFile file((dir / PointFile(k, "state")).string());
  file.Write(Seal(w.Take()));
  file.Commit();
}

}  // namespace

std::string PassName(Pass pass) {
  switch (pass) {
    case Pass::kPoints:
      return "points";
    case Pass::kTrain:
      return "train";
    case Pass::kTest:
      return "test";
  }
  return "";
}

ShardSpec ParseShard(const std::string& shard, const std::string& pass) {
  ShardSpec s;
  int k = 0, n = 0;
  char extra = 0;
  if (std::sscanf(shard.c_str(), "%d/%d%c", &k, &n, &extra) != 2 || n < 1 || k < 1 || k > n)
    throw Error("--shard '" + shard + "' is not K/N with 1 <= K <= N (e.g. 3/8)");
  s.index = k;
  s.count = n;
  if (pass == "points")
    s.pass = Pass::kPoints;
  else if (pass == "train")
    s.pass = Pass::kTrain;
  else if (pass == "test")
    s.pass = Pass::kTest;
  else
    throw Error("--pass '" + pass + "' is not points, train or test");
  return s;
}

int64_t ShardImages(const Config& config, const ShardSpec& spec) {
  int64_t images = 0;
  const std::vector<SweepPoint> points = config.SweepPoints();
  for (size_t k = 0; k < points.size(); ++k) {
    if (!Runs(spec, k)) continue;
    const StudyPipeline p(config.AtPoint(points[k]));
    if (spec.pass == Pass::kPoints) images += p.ImagesPerRun();
    if (spec.pass == Pass::kTrain) {
      const auto [g0, g1] = PartOf(p.TrainingGroups(), spec);
      images += p.GroupImages(g0, g1);
    }
    if (spec.pass == Pass::kTest) {
      const auto [t0, t1] = PartOf(p.split().test, spec);
      images += 2 * (t1 - t0);
    }
  }
  return images;
}

bool RunShard(const Config& config, const ShardSpec& spec, const fs::path& dir,
              const std::vector<std::string>& training_dirs, ProgressReporter* progress,
              const std::atomic<bool>* stop) {
  auto stopped = [&] { return stop && stop->load(); };
  Manifest manifest;
  manifest.spec = spec;
  manifest.version = STEREOBS_VERSION;
  manifest.config_toml = config.ToToml();
  const std::string identity = Identity(manifest.config_toml);
  std::vector<Manifest> training;
  if (spec.pass == Pass::kTest) {
    std::vector<Manifest> read;
    for (const std::string& d : training_dirs) read.push_back(ReadManifest(d));
    training = CheckShardSet(std::move(read), {Pass::kTrain}, "training shards (--training)");
    if (training.front().config_toml != manifest.config_toml)
      throw Error("the training shards ran another configuration than this test shard's");
  } else if (!training_dirs.empty()) {
    throw Error("--training is for --pass test only");
  }
  WriteManifest(dir, manifest);

  const std::vector<SweepPoint> points = config.SweepPoints();
  for (size_t k = 0; k < points.size(); ++k) {
    if (!Runs(spec, k)) continue;
    const auto start = Clock::now();
    try {
      const StudyPipeline pipeline(config.AtPoint(points[k]));
      const int64_t groups = pipeline.TrainingGroups(), batch = GroupsPerRound();
      if (spec.pass == Pass::kTrain) {
        // The header, then each group's moments as a piece of its own.
        const auto [g0, g1] = PartOf(groups, spec);
        io::AtomicFile file((dir / PointFile(k, "train")).string());
        ByteWriter header;
        header.PutString(identity);
        header.Put<uint64_t>(k);
        header.Put<int64_t>(g0);
        header.Put<int64_t>(g1);
        WritePiece(file, header);
        std::string buffer;
        for (int64_t g = g0; g < g1; g += batch) {
          const auto parts = pipeline.TrainGroups(g, std::min(g1, g + batch), progress, stop);
          if (stopped()) return false;
          for (const TrainingPartial& p : parts) {
            ByteWriter w(std::move(buffer));
            p.Write(w);
            WritePiece(file, w);
            buffer = w.Take();
          }
        }
        file.Commit();
      } else if (spec.pass == Pass::kPoints) {
        // The whole point, as one process runs it.
        LocalCommunicator local;
        PointState state = PointState::Fresh(pipeline);
        if (!AdvancePoint(pipeline, local, state, {progress, stop, {}, 0})) return false;
        WriteState(dir, identity, k, state.training, state.statistics, 0, state.tested);
      } else {
        const TrainingPartial total = FoldTraining(training, k, pipeline);
        const auto [t0, t1] = PartOf(pipeline.split().test, spec);
        const observer::TrainedObservers trained = pipeline.Train(total);
        observer::Statistics statistics = pipeline.NewStatistics();
        for (int64_t t = t0; t < t1; t += kTestChunk)
          if (!pipeline.Test(trained, t, std::min(t1, t + kTestChunk), statistics, progress, stop))
            return false;
        WriteState(dir, identity, k, total, statistics, t0, t1);
      }
      manifest.seconds[k] = std::chrono::duration<double>(Clock::now() - start).count();
    } catch (const Error& e) {
      manifest.failed[k] = e.what();
    }
    WriteManifest(dir, manifest);
  }
  manifest.complete = true;
  WriteManifest(dir, manifest);
  return true;
}

Config ReadShardConfig(const std::vector<std::string>& dirs) {
  std::vector<Manifest> read;
  for (const std::string& d : dirs) read.push_back(ReadManifest(d));
  const std::vector<Manifest> shards =
      CheckShardSet(std::move(read), {Pass::kPoints, Pass::kTest}, "shards to merge");
  Config config(StudySchema());
  config.MergeString(shards.front().config_toml, Describe(shards.front()));
  return config;
}

void MergeShards(const std::vector<std::string>& dirs, const Config& config, StudyResults& results,
                 const std::function<void(const PointOutcome&)>& on_point) {
  std::vector<Manifest> read;
  for (const std::string& d : dirs) read.push_back(ReadManifest(d));
  const std::vector<Manifest> shards =
      CheckShardSet(std::move(read), {Pass::kPoints, Pass::kTest}, "shards to merge");
  const bool by_points = shards.front().spec.pass == Pass::kPoints;
  const int n = shards.front().spec.count;
  const std::vector<SweepPoint> points = config.SweepPoints();
  for (size_t k = 0; k < points.size(); ++k) {
    double seconds = 0;
    PointOutcome outcome;
    try {
      const StudyPipeline pipeline(config.AtPoint(points[k]));
      std::vector<const Manifest*> holders;
      if (by_points)
        holders.push_back(&shards[k % static_cast<size_t>(n)]);
      else
        for (const Manifest& m : shards) holders.push_back(&m);
      std::optional<TrainingPartial> total;
      std::string training_bytes;
      observer::Statistics statistics = pipeline.NewStatistics();
      int64_t next = 0;  // the first test image no shard has given yet
      for (const Manifest* m : holders) {
        if (auto f = m->failed.find(k); f != m->failed.end()) throw Error(f->second);
        if (!m->seconds.count(k))
          throw Error(Describe(*m) + " did not finish point " + std::to_string(k));
        seconds += m->seconds.at(k);
        const std::string bytes = ReadPointFile(*m, k, "state");
        const std::string what = QuotedPath(m->dir / PointFile(k, "state"));
        ByteReader r(Unseal(bytes, what), what);
        if (r.GetString() != Identity(m->config_toml) || r.Get<uint64_t>() != k)
          r.Fail("it is not this shard's point " + std::to_string(k));
        const int64_t t0 = r.Get<int64_t>(), t1 = r.Get<int64_t>();
        if (t0 != next || t1 < t0 || t1 > pipeline.split().test)
          r.Fail("its test images do not follow the previous shard's");
        TrainingPartial p = pipeline.NewPartial();
        p.Read(r);
        ByteWriter again;
        p.Write(again);
        if (!total) {
          total = std::move(p);
          training_bytes = again.Take();
        } else if (again.bytes() != training_bytes) {
          r.Fail("its training moments differ from shard 1's: the shards did not train alike");
        }
        ReadStatistics(r, statistics, t0, t1);
        r.ExpectEnd();
        next = t1;
      }
      if (next != pipeline.split().test)
        throw Error("the shards miss test images of point " + std::to_string(k));
      const observer::TrainedObservers trained = pipeline.Train(*total);
      outcome = RecordPoint(pipeline, trained, *total, std::move(statistics), k, points[k], results,
                            seconds);
    } catch (const Error& e) {
      outcome = RecordFailure(k, points[k], e.what(), results);
    }
    if (on_point) on_point(outcome);
  }
}

}  // namespace stereobs::study
