#include "stereobs/io/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "stereobs/core/error.h"

namespace stereobs::io {
namespace {

constexpr std::string_view kTempPrefix = ".stereobs-tmp-";

std::string Reason(int error) { return error ? std::strerror(error) : "unknown error"; }

// fsync by path, for files a library wrote and closed.
int SyncPath(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return errno;
  const int status = ::fsync(fd) == 0 ? 0 : errno;
  ::close(fd);
  return status;
}

void RenameInto(const std::string& temp, const std::string& path) {
  if (std::rename(temp.c_str(), path.c_str()) != 0) {
    const int error = errno;
    std::remove(temp.c_str());
    throw Error("cannot write '" + path +
                "': renaming its temporary file failed: " + Reason(error));
  }
}

}  // namespace

std::string TemporaryNameFor(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path p(path);
  const std::string name = std::string(kTempPrefix) + std::to_string(::getpid()) + "-" +
                           std::to_string(counter++) + "-" + p.filename().string();
  return (p.parent_path() / name).string();
}

bool IsTemporaryName(std::string_view file_name) {
  return file_name.substr(0, kTempPrefix.size()) == kTempPrefix;
}

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)), temp_(TemporaryNameFor(path_)) {
  file_ = std::fopen(temp_.c_str(), "wbx");
  if (!file_) throw Error("cannot write '" + path_ + "': " + Reason(errno));
}

AtomicFile::~AtomicFile() {
  if (file_) {
    std::fclose(file_);
    std::remove(temp_.c_str());
  }
}

void AtomicFile::Fail(const std::string& what, int error) {
  if (file_) std::fclose(file_);
  file_ = nullptr;
  std::remove(temp_.c_str());
  throw Error("error writing '" + path_ + "' (" + what + "): " + Reason(error));
}

void AtomicFile::Write(const void* data, size_t bytes) {
  if (!file_) throw Error("error writing '" + path_ + "': the file is already closed");
  if (bytes > 0 && std::fwrite(data, 1, bytes, file_) != bytes) Fail("write", errno);
}

void AtomicFile::Commit() {
  if (!file_) throw Error("error writing '" + path_ + "': the file is already closed");
  if (std::ferror(file_)) Fail("write", errno);
  if (std::fflush(file_) != 0) Fail("flush", errno);
  if (::fsync(::fileno(file_)) != 0 && errno != EINVAL) Fail("sync", errno);
  std::FILE* f = file_;
  file_ = nullptr;
  if (std::fclose(f) != 0) {
    const int error = errno;
    std::remove(temp_.c_str());
    throw Error("error writing '" + path_ + "' (close): " + Reason(error));
  }
  RenameInto(temp_, path_);
}

void WriteAtomically(const std::string& path,
                     const std::function<void(const std::string&)>& write) {
  const std::string temp = TemporaryNameFor(path);
  try {
    write(temp);
    struct stat st {};
    if (::stat(temp.c_str(), &st) != 0 || !S_ISREG(st.st_mode) || st.st_size == 0)
      throw Error("error writing '" + path + "': nothing was written");
    const int error = SyncPath(temp);
    if (error != 0 && error != EINVAL)
      throw Error("error writing '" + path + "' (sync): " + Reason(error));
  } catch (...) {
    std::remove(temp.c_str());
    throw;
  }
  RenameInto(temp, path);
}

void WriteTextFile(const std::string& path, std::string_view text) {
  AtomicFile out(path);
  out.Write(text);
  out.Commit();
}

}  // namespace stereobs::io
