// A study split into shards for array jobs, without MPI, and merged back into the results
// directory one run would have written, byte for byte (timings aside).
//
// - By points (`--shard K/N`): shard K runs the sweep points k with k mod N = K - 1, whole.
// - By units of work, in the task's passes (study/task.h), for studies with few points: a
//   shard of pass P runs the K-th N-th of the units of every phase of P, each unit's result
//   kept on its own; the shards of the next pass fold them (`--training DIR...`: the pass
//   before's shards) in unit order, the same fold as one run, and so on. Detection's passes
//   are train (the example and the training groups) and test (the test images, scored with
//   the templates of the fold); estimation's reference, train and test.
// A shard is a rank whose messages go to a file: a point's file is the one partial format
// (study/partial_file.h) that checkpoints use. `stereobs merge OUT DIR...` takes the shards by
// points, or those of the last pass, checks that they are one study (the same version and
// configuration, N of them, each once, every one complete), folds them and writes OUT, reading
// no image data.
//
// A shard directory holds shard.json (what it is, and which points it finished or failed) and
// per point one binary file, point-NNN.partial.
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

inline constexpr const char* kPointsPass = "points";

struct ShardSpec {
  int index = 1, count = 1;     // shard K of N, 1 <= K <= N
  std::string pass = "points";  // or one of the task's passes (TaskPlan::passes)
};

// "K/N" and a pass ("points", or a pass of the study's task: "train", "test" for detection);
// an Error saying what is wrong. The pass is checked against the task when the shard runs.
ShardSpec ParseShard(const std::string& shard, const std::string& pass);

// The images shard `spec` processes (for its progress).
int64_t ShardImages(const Config& config, const ShardSpec& spec);

// Runs the shard into `dir` (an empty, locked output directory); a pass after the first reads
// the shards of the pass before in `training`. Returns false when `stop` ended it (shard.json then
// says incomplete).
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
