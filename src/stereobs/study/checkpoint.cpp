#include "stereobs/study/checkpoint.h"

#include <cstdio>
#include <limits>

#include "stereobs/core/error.h"
#include "stereobs/core/files.h"
#include "stereobs/study/partial_file.h"

namespace stereobs::study {
namespace {

namespace fs = std::filesystem;

}  // namespace

std::string ReadBinaryFile(const fs::path& path, const std::string& what) {
  // As large as the memory allows: ReadRegularFile checks that before reading.
  return ReadRegularFile(path.string(), what, std::numeric_limits<uint64_t>::max());
}

CheckpointStore::CheckpointStore(fs::path study_dir, const Config& config)
    : dir_(std::move(study_dir) / kDirectory), identity_(PartialIdentity(config.ToToml())) {}

fs::path CheckpointStore::PathOf(size_t point) const {
  char name[32];
  std::snprintf(name, sizeof name, "point-%03zu.state", point);
  return dir_ / name;
}

void CheckpointStore::Save(size_t point, const PointTask& task, const TaskPartial& partial,
                           double seconds) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw Error("cannot create '" + dir_.string() + "': " + ec.message());
  PartialFileWriter file(PathOf(point), identity_, point, seconds, task.extent(), partial);
  file.Commit();
}

std::optional<CheckpointStore::Saved> CheckpointStore::Load(size_t point,
                                                            const PointTask& task) const {
  const fs::path path = PathOf(point);
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(path, ec))) return std::nullopt;
  PartialFileReader file(path, identity_, point);
  Saved saved{file.ReadPartial(task), file.seconds()};
  if (!file.ranges().empty()) file.Fail("a checkpoint holds no units of its own");
  file.ExpectEnd();
  return saved;
}

void CheckpointStore::RemoveAll() {
  std::error_code ec;
  fs::remove_all(dir_, ec);
  if (ec) throw Error("cannot remove '" + dir_.string() + "': " + ec.message());
}

}  // namespace stereobs::study
