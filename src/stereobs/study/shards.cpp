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
#include "stereobs/study/partial_file.h"
#include "stereobs/study/record.h"
#include "stereobs/study/study_config.h"

namespace stereobs::study {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr const char* kManifest = "shard.json";

std::string PointFile(size_t k) {
  char name[40];
  std::snprintf(name, sizeof name, "point-%03zu.partial", k);
  return name;
}

bool ByPoints(const ShardSpec& s) { return s.pass == kPointsPass; }

// Whether the shard works on point k: by points, the points k mod N = K - 1; else all.
bool Runs(const ShardSpec& s, size_t k) {
  return !ByPoints(s) || static_cast<int>(k % s.count) == s.index - 1;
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
      {"kind", "stereobs shard"},    {"software", {{"name", "stereobs"}, {"version", m.version}}},
      {"shard", m.spec.index},       {"shards", m.spec.count},
      {"pass", m.spec.pass},         {"complete", m.complete},
      {"finished_points", done},     {"failed_points", failed},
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
                  " (pass \"" + pass + "\") is not K/N with 1 <= K <= N and a pass; run the " +
                  "shard again");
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
         std::to_string(m.spec.count) + ", pass " + m.spec.pass + ")";
}

// Checks that `shards` are the N complete shards of one study and of `pass`, of this version
// of stereobs; returns them ordered by shard number.
std::vector<Manifest> CheckShardSet(std::vector<Manifest> shards,
                                    const std::vector<std::string>& passes,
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

// Shard m's file of point k, opened and its header checked.
PartialFileReader OpenPointFile(const Manifest& m, size_t k) {
  if (auto f = m.failed.find(k); f != m.failed.end()) throw Error(f->second);
  const fs::path path = m.dir / PointFile(k);
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(path, ec)))
    throw Error(Describe(m) + " lacks '" + path.filename().string() + "' of point " +
                std::to_string(k));
  return PartialFileReader(path, PartialIdentity(m.config_toml), k);
}

// The pass named `name` of `plan`; an Error listing the passes when there is none.
const TaskPass& PassOf(const TaskPlan& plan, const std::string& name, const std::string& task) {
  std::string names = kPointsPass;
  for (const TaskPass& p : plan.passes) {
    if (p.name == name) return p;
    names += ", " + p.name;
  }
  throw Error("--pass '" + name + "' is not a pass of the " + task + " task (" + names + ")");
}

// Point k's partial from the files of one pass's shards (in shard order): the fold they began
// from (the same in every file), then the units of each of the pass's phases, shard after shard,
// in unit order. `seconds` gains the time each shard spent on the point.
std::unique_ptr<TaskPartial> FoldShards(const std::vector<Manifest>& shards, size_t k,
                                        const TaskPass& pass, const PointTask& task,
                                        std::vector<PartialFileReader>& files, double* seconds) {
  std::unique_ptr<TaskPartial> total;
  std::string begun;
  std::vector<std::vector<UnitRange>> ranges;
  for (size_t s = 0; s < shards.size(); ++s) {
    PartialFileReader& file = files[s];
    if (seconds) {
      if (!shards[s].seconds.count(k))
        throw Error(Describe(shards[s]) + " did not finish point " + std::to_string(k));
      *seconds += shards[s].seconds.at(k);
    }
    std::unique_ptr<TaskPartial> p = file.ReadPartial(task);
    if (p->phase != pass.first || p->done != 0) file.Fail("it did not begin where its pass begins");
    ByteWriter again;
    p->Write(again);
    if (!total) {
      total = std::move(p);
      begun = again.Take();
    } else if (again.bytes() != begun) {
      file.Fail("it began from another fold than shard 1's: the shards did not run alike");
    }
    ranges.push_back(file.ranges());
  }
  for (size_t phase = pass.first; phase < pass.end; ++phase) {
    for (size_t s = 0; s < shards.size(); ++s) {
      const std::vector<UnitRange>& r = ranges[s];
      const size_t at = phase - pass.first;
      if (r.size() != pass.end - pass.first || r[at].phase != phase || r[at].begin != total->done)
        files[s].Fail("its units do not follow the previous shard's");
      for (int64_t u = r[at].begin; u < r[at].end; ++u) {
        const auto unit = files[s].NextUnit(task, phase);
        task.Fold(phase, u, *unit, *total);
        total->done = u + 1;
      }
    }
    if (total->done != task.plan().phases[phase].units())
      throw Error("the shards miss units of point " + std::to_string(k) + "'s " +
                  task.plan().phases[phase].name + " phase");
    total->phase = phase + 1;
    total->done = 0;
  }
  for (PartialFileReader& f : files) f.ExpectEnd();
  return total;
}

std::vector<PartialFileReader> OpenPointFiles(const std::vector<Manifest>& shards, size_t k) {
  std::vector<PartialFileReader> files;
  for (const Manifest& m : shards) files.push_back(OpenPointFile(m, k));
  return files;
}

}  // namespace

ShardSpec ParseShard(const std::string& shard, const std::string& pass) {
  ShardSpec s;
  int k = 0, n = 0;
  char extra = 0;
  if (std::sscanf(shard.c_str(), "%d/%d%c", &k, &n, &extra) != 2 || n < 1 || k < 1 || k > n)
    throw Error("--shard '" + shard + "' is not K/N with 1 <= K <= N (e.g. 3/8)");
  s.index = k;
  s.count = n;
  // Every task names its passes from these (study/task.h TaskPlan::passes).
  if (pass != kPointsPass && pass != "train" && pass != "normalize" && pass != "test")
    throw Error("--pass '" + pass + "' is not points, train, normalize (search) or test");
  s.pass = pass;
  return s;
}

int64_t ShardImages(const Config& config, const ShardSpec& spec) {
  const Task& task = TaskOf(config);
  int64_t images = 0;
  const std::vector<SweepPoint> points = config.SweepPoints();
  for (size_t k = 0; k < points.size(); ++k) {
    if (!Runs(spec, k)) continue;
    const TaskPlan plan = task.Plan(config.AtPoint(points[k]));
    if (ByPoints(spec)) {
      images += plan.Images();
      continue;
    }
    const TaskPass& pass = PassOf(plan, spec.pass, task.name());
    for (size_t phase = pass.first; phase < pass.end; ++phase) {
      const auto [u0, u1] = PartOf(plan.phases[phase].units(), spec);
      images += plan.phases[phase].Images(u0, u1);
    }
  }
  return images;
}

bool RunShard(const Config& config, const ShardSpec& spec, const fs::path& dir,
              const std::vector<std::string>& before_dirs, ProgressReporter* progress,
              const std::atomic<bool>* stop) {
  const Task& kind = TaskOf(config);
  Manifest manifest;
  manifest.spec = spec;
  manifest.version = STEREOBS_VERSION;
  manifest.config_toml = config.ToToml();
  const std::string identity = PartialIdentity(manifest.config_toml);
  const std::vector<SweepPoint> points = config.SweepPoints();
  // The pass and the one before it, from the first point's plan (every point has the same).
  std::vector<Manifest> before;
  if (!ByPoints(spec)) {
    const TaskPlan plan = kind.Plan(config.AtPoint(points.front()));
    const TaskPass& pass = PassOf(plan, spec.pass, kind.name());
    if (pass.first > 0) {
      const TaskPass& previous = *(&pass - 1);
      std::vector<Manifest> read;
      for (const std::string& d : before_dirs) read.push_back(ReadManifest(d));
      before = CheckShardSet(std::move(read), {previous.name},
                             "shards of the pass before (--training, pass " + previous.name + ")");
      if (before.front().config_toml != manifest.config_toml)
        throw Error("the shards of the pass before ran another configuration than this shard's");
    } else if (!before_dirs.empty()) {
      throw Error("--training is for the passes after the first (" + pass.name + " is the first)");
    }
  } else if (!before_dirs.empty()) {
    throw Error("--training is for the passes after the first, not for --pass points");
  }
  WriteManifest(dir, manifest);

  for (size_t k = 0; k < points.size(); ++k) {
    if (!Runs(spec, k)) continue;
    const auto start = Clock::now();
    try {
      const std::unique_ptr<PointTask> task = kind.Build(config.AtPoint(points[k]));
      const TaskPlan& plan = task->plan();
      if (ByPoints(spec)) {
        // The whole point, as one process runs it.
        LocalCommunicator local;
        std::unique_ptr<TaskPartial> state = task->NewPartial();
        if (!AdvancePoint(*task, local, *state, {progress, stop, {}, 0})) return false;
        PartialFileWriter file(dir / PointFile(k), identity, k, 0, task->extent(), *state);
        file.Commit();
      } else {
        const TaskPass& pass = PassOf(plan, spec.pass, kind.name());
        std::unique_ptr<TaskPartial> begun;
        if (pass.first == 0) {
          begun = task->NewPartial();
        } else {
          std::vector<PartialFileReader> files = OpenPointFiles(before, k);
          begun = FoldShards(before, k, *(&pass - 1), *task, files, nullptr);
        }
        std::vector<UnitRange> ranges;
        for (size_t phase = pass.first; phase < pass.end; ++phase) {
          const auto [u0, u1] = PartOf(plan.phases[phase].units(), spec);
          ranges.push_back({phase, u0, u1});
        }
        PartialFileWriter file(dir / PointFile(k), identity, k, 0, task->extent(), *begun, ranges);
        for (const UnitRange& r : ranges) {
          std::unique_ptr<PhaseContext> context;
          if (plan.phases[r.phase].needs_context && r.begin < r.end)
            context = task->MakeContext(r.phase, task->ContextBytes(r.phase, *begun));
          if (!RunUnits(*task, r.phase, context.get(), r.begin, r.end, progress, stop,
                        [&](int64_t, const UnitResult& result) { file.Add(result); }))
            return false;
        }
        file.Commit();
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

namespace {

// The shards to merge: by points, or the last pass's of the study's task.
std::vector<Manifest> MergeSet(const std::vector<std::string>& dirs) {
  std::vector<Manifest> read;
  for (const std::string& d : dirs) read.push_back(ReadManifest(d));
  std::vector<std::string> passes = {kPointsPass};
  if (!read.empty()) {
    Config config(StudySchema());
    config.MergeString(read.front().config_toml, Describe(read.front()));
    const TaskPlan plan = TaskOf(config).Plan(config.AtPoint(config.SweepPoints().front()));
    if (!plan.passes.empty()) passes.push_back(plan.passes.back().name);
  }
  return CheckShardSet(std::move(read), passes, "shards to merge (by points, or of the last pass)");
}

}  // namespace

Config ReadShardConfig(const std::vector<std::string>& dirs) {
  const std::vector<Manifest> shards = MergeSet(dirs);
  Config config(StudySchema());
  config.MergeString(shards.front().config_toml, Describe(shards.front()));
  return config;
}

void MergeShards(const std::vector<std::string>& dirs, const Config& config, StudyResults& results,
                 const std::function<void(const PointOutcome&)>& on_point) {
  const std::vector<Manifest> shards = MergeSet(dirs);
  const bool by_points = ByPoints(shards.front().spec);
  const int n = shards.front().spec.count;
  const Task& kind = TaskOf(config);
  const std::vector<SweepPoint> points = config.SweepPoints();
  for (size_t k = 0; k < points.size(); ++k) {
    PointOutcome outcome;
    try {
      std::vector<Manifest> holders;
      if (by_points)
        holders.push_back(shards[k % static_cast<size_t>(n)]);
      else
        holders = shards;
      std::vector<PartialFileReader> files = OpenPointFiles(holders, k);
      // The point as the shards saw it, without its image data: the finish reads none.
      const std::unique_ptr<PointTask> task =
          kind.Build(config.AtPoint(points[k]), ImageData{false, files.front().extent()});
      double seconds = 0;
      std::unique_ptr<TaskPartial> total;
      if (by_points) {
        if (!holders.front().seconds.count(k))
          throw Error(Describe(holders.front()) + " did not finish point " + std::to_string(k));
        seconds = holders.front().seconds.at(k);
        total = files.front().ReadPartial(*task);
        if (!total->Complete(task->plan()) || !files.front().ranges().empty())
          files.front().Fail("it does not hold the finished point");
        files.front().ExpectEnd();
      } else {
        total = FoldShards(holders, k, task->plan().passes.back(), *task, files, &seconds);
      }
      outcome = RecordPoint(*task, *total, k, points[k], results, seconds);
    } catch (const Error& e) {
      outcome = RecordFailure(k, points[k], e.what(), results);
    }
    if (on_point) on_point(outcome);
  }
}

}  // namespace stereobs::study
