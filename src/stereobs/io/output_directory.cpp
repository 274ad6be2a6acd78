#include "stereobs/io/output_directory.h"

#include <fcntl.h>
#include <stdio.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "stereobs/core/error.h"
#include "stereobs/io/atomic_file.h"

namespace stereobs::io {
namespace {

namespace fs = std::filesystem;

std::string Quoted(const fs::path& p) { return "'" + p.string() + "'"; }

// Locks DIR/.stereobs-lock (creating it) and writes this process into it; the file descriptor
// stays open for as long as the lock is held.
int LockDirectory(const fs::path& dir) {
  const fs::path lock = dir / kLockFileName;
  for (int attempt = 0; attempt < 20; ++attempt) {
    const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0)
      throw Error("cannot use output directory " + Quoted(dir) + ": " + std::strerror(errno));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int error = errno;
      char holder[256] = {};
      const ssize_t n = ::pread(fd, holder, sizeof holder - 1, 0);
      ::close(fd);
      if (error != EWOULDBLOCK)
        throw Error("cannot lock output directory " + Quoted(dir) + ": " + std::strerror(error));
      std::string who = n > 0 ? std::string(holder, static_cast<size_t>(n)) : "";
      while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
      throw Error("output directory " + Quoted(dir) + " is in use by another stereobs run (" +
                  (who.empty() ? std::string("process unknown") : who) +
                  "); wait for it to finish or choose another output directory");
    }
    // The lock file may have been replaced (a swap by the run that held it) between open and
    // flock: then this lock guards nothing, and we try again.
    struct stat held {
    }, now{};
    if (::fstat(fd, &held) == 0 && ::stat(lock.c_str(), &now) == 0 && held.st_ino == now.st_ino &&
        held.st_dev == now.st_dev) {
      char host[128] = {};
      ::gethostname(host, sizeof host - 1);
      const std::string who =
          "process " + std::to_string(::getpid()) + " on " + std::string(host) + "\n";
      if (::ftruncate(fd, 0) != 0 ||
          ::pwrite(fd, who.data(), who.size(), 0) != static_cast<ssize_t>(who.size()))
        throw Error("cannot write the lock file in " + Quoted(dir) + ": " + std::strerror(errno));
      return fd;
    }
    ::close(fd);
  }
  throw Error("cannot lock output directory " + Quoted(dir) + ": it keeps being replaced");
}

void Unlock(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

// The entries of `dir` other than the lock file, after removing temporary files that a killed
// writer left (safe: we hold the lock).
std::vector<std::string> Contents(const fs::path& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name == kLockFileName) continue;
    if (IsTemporaryName(name)) {
      fs::remove(entry.path(), ec);
      continue;
    }
    names.push_back(name);
  }
  if (ec) throw Error("cannot read output directory " + Quoted(dir) + ": " + ec.message());
  return names;
}

void MakeDirectory(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error("cannot create output directory " + Quoted(dir) + ": " + ec.message());
  if (!fs::is_directory(dir, ec))
    throw Error("cannot use " + Quoted(dir) + " as an output directory: it is not a directory");
}

// DIR's hidden sibling ".DIR<suffix>".
fs::path Sibling(const fs::path& dir, const char* suffix) {
  std::string name(1, '.');
  name += dir.filename().string();
  name += suffix;
  return dir.parent_path() / name;
}

void RemoveAllBut(const fs::path& dir, const std::string& keep) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec))
    if (entry.path().filename() != keep) fs::remove_all(entry.path(), ec);
  if (ec) throw Error("cannot clear " + Quoted(dir) + ": " + ec.message());
}

}  // namespace

OutputDirectory OutputDirectory::Open(const std::string& dir, bool force) {
  if (dir.empty()) throw Error("the output directory must not be empty");
  OutputDirectory out;
  out.final_ = fs::absolute(dir).lexically_normal();
  if (out.final_.filename().empty()) out.final_ = out.final_.parent_path();
  if (out.final_ == out.final_.root_path())
    throw Error("the root directory cannot be an output directory");
  MakeDirectory(out.final_);
  std::error_code ec;
  const bool had_lock = fs::exists(out.final_ / kLockFileName, ec);
  out.final_lock_ = LockDirectory(out.final_);
  out.path_ = out.final_;
  const std::vector<std::string> contents = Contents(out.final_);
  if (contents.empty()) return out;

  const bool ours = had_lock || fs::exists(out.final_ / "results.json", ec) ||
                    fs::exists(out.final_ / "volume.json", ec) ||
                    fs::exists(out.final_ / "meta.json", ec);
  if (!force) {
    std::string holds = "is not empty (it holds '" + contents.front() + "'" +
                        (contents.size() > 1 ? " and more)" : ")");
    for (const char* marker : {"results.json", "volume.json", "meta.json"})
      if (fs::exists(out.final_ / marker, ec))
        holds = std::string("already holds a ") +
                (marker == std::string("results.json") ? "study" : "stereobs output") + " (" +
                marker + ")";
    throw Error("output directory " + Quoted(out.final_) + " " + holds +
                "; choose another output directory or pass --force to replace it");
  }
  if (!ours)
    throw Error("output directory " + Quoted(out.final_) +
                " holds files that stereobs did not write; --force replaces only a "
                "directory stereobs wrote. Choose another output directory");
  // Build the new output beside the old one.
  out.path_ = Sibling(out.final_, ".stereobs-new");
  MakeDirectory(out.path_);
  out.staging_lock_ = LockDirectory(out.path_);
  RemoveAllBut(out.path_, kLockFileName);
  return out;
}

OutputDirectory OutputDirectory::Reopen(const std::string& dir) {
  OutputDirectory out;
  out.final_ = fs::absolute(dir).lexically_normal();
  if (out.final_.filename().empty()) out.final_ = out.final_.parent_path();
  std::error_code ec;
  if (!fs::is_directory(out.final_, ec)) throw Error(Quoted(out.final_) + " is not a directory");
  out.final_lock_ = LockDirectory(out.final_);
  out.path_ = out.final_;
  // A killed run may have left temporary files anywhere below (a point's files are written
  // in points/NNN/): remove them all, as Contents does at the top (we hold the lock).
  std::vector<fs::path> stale;
  for (auto it = fs::recursive_directory_iterator(out.final_, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec))
    if (IsTemporaryName(it->path().filename().string())) stale.push_back(it->path());
  for (const fs::path& p : stale) fs::remove(p, ec);
  return out;
}

OutputDirectory::OutputDirectory(OutputDirectory&& o) noexcept
    : final_(std::move(o.final_)),
      path_(std::move(o.path_)),
      final_lock_(o.final_lock_),
      staging_lock_(o.staging_lock_) {
  o.final_lock_ = o.staging_lock_ = -1;
}

OutputDirectory::~OutputDirectory() {
  Unlock(staging_lock_);
  Unlock(final_lock_);
}

DirectoryLock DirectoryLock::Acquire(const fs::path& dir) {
  return DirectoryLock(LockDirectory(dir));
}

DirectoryLock::~DirectoryLock() { Unlock(fd_); }

void OutputDirectory::Commit() {
  if (!staged()) return;
  if (::renameat2(AT_FDCWD, path_.c_str(), AT_FDCWD, final_.c_str(), RENAME_EXCHANGE) != 0) {
    const int error = errno;
    if (error != EINVAL && error != ENOSYS)
      throw Error("cannot put the new output in place of " + Quoted(final_) + ": " +
                  std::strerror(error) + "; it is complete in " + Quoted(path_));
    // A file system without atomic exchange: two renames, the old output kept until the new
    // one is in place.
    const fs::path old = Sibling(final_, ".stereobs-old");
    std::error_code ec;
    fs::remove_all(old, ec);
    if (std::rename(final_.c_str(), old.c_str()) != 0 ||
        std::rename(path_.c_str(), final_.c_str()) != 0)
      throw Error("cannot put the new output in place of " + Quoted(final_) + ": " +
                  std::strerror(errno) + "; it is complete in " + Quoted(path_));
    fs::remove_all(old, ec);
    path_ = final_;
    return;
  }
  // The staging name now holds the old output.
  std::error_code ec;
  fs::remove_all(path_, ec);
  path_ = final_;
}

}  // namespace stereobs::io
