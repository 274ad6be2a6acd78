#include "stereobs/study/checkpoint.h"

#include <cstdio>
#include <limits>

#include "stereobs/core/error.h"
#include "stereobs/core/files.h"
#include "stereobs/io/atomic_file.h"

namespace stereobs::study {
namespace {

namespace fs = std::filesystem;

constexpr const char* kMagic = "stereobs checkpoint 1\n";

}  // namespace

std::string ReadBinaryFile(const fs::path& path, const std::string& what) {
  // A state is as large as the memory allows: ReadRegularFile checks that before reading.
  return ReadRegularFile(path.string(), what, std::numeric_limits<uint64_t>::max());
}

CheckpointStore::CheckpointStore(fs::path study_dir, const Config& config)
    : dir_(std::move(study_dir) / kDirectory),
      identity_(std::string(kMagic) + STEREOBS_VERSION + "\n" + config.ToToml()) {}

fs::path CheckpointStore::PathOf(size_t point) const {
  char name[32];
  std::snprintf(name, sizeof name, "point-%03zu.state", point);
  return dir_ / name;
}

void CheckpointStore::Save(size_t point, const PointState& state, double seconds) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw Error("cannot create '" + dir_.string() + "': " + ec.message());
  ByteWriter w;
  w.PutString(identity_);
  w.Put<uint64_t>(point);
  w.Put<double>(seconds);
  state.Write(w);
  io::AtomicFile file(PathOf(point).string());
  file.Write(Seal(w.Take()));
  file.Commit();
}

std::optional<CheckpointStore::Saved> CheckpointStore::Load(size_t point,
                                                            const StudyPipeline& pipeline) const {
  const fs::path path = PathOf(point);
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(path, ec))) return std::nullopt;
  const std::string bytes = ReadBinaryFile(path, "checkpoint");
  const std::string what = "the checkpoint '" + path.string() + "'";
  ByteReader r(Unseal(bytes, what), what);
  if (r.GetString() != identity_)
    r.Fail("it was saved by another version of stereobs or for another configuration");
  if (r.Get<uint64_t>() != point) r.Fail("it is another point's");
  const double seconds = r.Get<double>();
  Saved saved{PointState::Read(r, pipeline), seconds};
  r.ExpectEnd();
  return saved;
}

void CheckpointStore::RemoveAll() {
  std::error_code ec;
  fs::remove_all(dir_, ec);
  if (ec) throw Error("cannot remove '" + dir_.string() + "': " + ec.message());
}

}  // namespace stereobs::study
