// A study split into shards for array jobs, without MPI, and merged back into the results
// directory one run would have written, byte for byte (timings aside).
//
// - By points (`--shard K/N`): shard K runs the sweep points k with k mod N = K - 1, whole.
// - By images, in two passes, for studies with few points:
//   `--shard K/N --pass train` trains the K-th N-th of every point's training groups, each
//   group's moments kept on its own; `--shard K/N --pass test --training DIR...` folds every
//   training shard's groups in index order (the same fold as one run), trains the templates
//   and scores the K-th N-th of the test images.
// `stereobs merge OUT DIR...` takes the shards of the first kind, or the test shards of the
// second, checks that they are one study (the same version and configuration, N of them, each
// once, every one complete) and writes OUT.
//
// A shard directory holds shard.json (what it is, and which points it finished or failed) and
// per point one binary file (point-NNN.state or .train).
//
//   ShardSpec spec = ParseShard("2/8", "test");
//   RunShard(config, spec, dir, training_dirs, &progress, &stop);
//   MergeShards(dirs, results, on_point);
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "stereobs/core/config.h"
#include "stereobs/core/progress.h"
#include "stereobs/study/results.h"
#include "stereobs/study/run.h"

namespace stereobs::study {

struct ShardSpec {
  enum class Pass { kPoints, kTrain, kTest };
  int index = 1, count = 1;  // shard K of N, 1 <= K <= N
  Pass pass = Pass::kPoints;
};

// "K/N" and a pass ("points", "train" or "test"); an Error saying what is wrong.
ShardSpec ParseShard(const std::string& shard, const std::string& pass);
std::string PassName(ShardSpec::Pass pass);

// The images shard `spec` processes (for its progress).
int64_t ShardImages(const Config& config, const ShardSpec& spec);

// Runs the shard into `dir` (an empty, locked output directory); the test pass reads the
// training shards in `training`. Returns false when `stop` ended it (shard.json then says
// incomplete).
bool RunShard(const Config& config, const ShardSpec& spec, const std::filesystem::path& dir,
              const std::vector<std::string>& training, ProgressReporter* progress,
              const std::atomic<bool>* stop);

// The configuration the shards in `dirs` ran, after checking that they are all of one study
// and that none is missing, repeated, incomplete or of the wrong pass: Errors that say which.
Config ReadShardConfig(const std::vector<std::string>& dirs);

// Every point of the shards' study into `results`, in order, as RunStudyPoints would have.
void MergeShards(const std::vector<std::string>& dirs, const Config& config, StudyResults& results,
                 const std::function<void(const PointOutcome&)>& on_point = {});

}  // namespace stereobs::study
