// A study's checkpoints: for each sweep point begun, its partial (study/task.h TaskPartial) in
// DIR/.checkpoint/point-NNN.state, in the one partial file format (study/partial_file.h),
// written atomically between rounds, when a run is stopped and when the point finishes. `stereobs
// run --resume DIR` reads them back: a finished point's result is rebuilt from its state (the same
// bytes as when it ran), a point begun goes on from its last round. Each file names the stereobs
// version and holds the study's configuration; one that does not match is an Error, never a silent
// mix of two studies. The directory is removed when the study completes.
//
//   CheckpointStore store(dir, config);
//   store.Save(k, point_task, partial, seconds);
//   if (auto saved = store.Load(k, point_task)) ...
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "stereobs/core/config.h"
#include "stereobs/study/task.h"

namespace stereobs::study {

class CheckpointStore {
 public:
  CheckpointStore(std::filesystem::path study_dir, const Config& config);

  struct Saved {
    std::unique_ptr<TaskPartial> partial;
    double seconds = 0;  // spent on the point so far
  };
  void Save(size_t point, const PointTask& task, const TaskPartial& partial, double seconds);
  // Point `point`'s partial, if saved; an Error when the file is damaged or of another study.
  std::optional<Saved> Load(size_t point, const PointTask& task) const;
  // Removes every checkpoint (the study is complete).
  void RemoveAll();

  const std::filesystem::path& dir() const { return dir_; }
  static constexpr const char* kDirectory = ".checkpoint";

 private:
  std::filesystem::path PathOf(size_t point) const;
  std::filesystem::path dir_;
  std::string identity_;  // the format, the version and the configuration
};

// The bytes of a whole regular file, as large as memory allows, or an Error naming `what` and
// the path (a FIFO, a device, a directory, too large).
std::string ReadBinaryFile(const std::filesystem::path& path, const std::string& what);

}  // namespace stereobs::study
