#include "stereobs/core/files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "stereobs/core/error.h"
#include "stereobs/core/memory.h"

namespace stereobs {

namespace {

std::string KindReason(const struct stat& st) {
  if (S_ISDIR(st.st_mode)) return "is a directory, not a file";
  if (S_ISFIFO(st.st_mode)) return "is a FIFO (named pipe), not a regular file";
  if (S_ISSOCK(st.st_mode)) return "is a socket, not a regular file";
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode)) return "is a device, not a regular file";
  if (!S_ISREG(st.st_mode)) return "is not a regular file";
  return "";
}

}  // namespace

uint64_t RequireRegularFile(const std::string& path, const std::string& what) {
  auto fail = [&](const std::string& reason) -> Error {
    return Error(what + " '" + path + "': " + reason);
  };
  if (path.empty()) throw Error(what + ": the path is empty");
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    const int error = errno;
    if (error == ENOENT) throw fail("no such file");
    if (error == ELOOP) throw fail("a loop of symbolic links");
    if (error == EACCES) throw fail("permission denied on the way to it");
    if (error == ENOTDIR) throw fail("a part of the path is not a directory");
    throw fail(std::strerror(error));
  }
  if (const std::string reason = KindReason(st); !reason.empty()) throw fail(reason);
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw fail(std::string("cannot be read: ") + std::strerror(errno));
  ::close(fd);
  return static_cast<uint64_t>(st.st_size);
}

std::string ReadRegularFile(const std::string& path, const std::string& what, uint64_t max_bytes) {
  auto fail = [&](const std::string& reason) -> Error {
    return Error(what + " '" + path + "': " + reason);
  };
  RequireRegularFile(path, what);
  // O_NONBLOCK: should the path have become a FIFO since, opening it does not wait for a writer.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw fail(std::string("cannot be read: ") + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw fail(std::string("cannot be read: ") + std::strerror(errno));
  if (const std::string reason = KindReason(st); !reason.empty()) throw fail(reason);
  const auto size = static_cast<uint64_t>(st.st_size);
  if (size > max_bytes)
    throw fail("is " + FormatBytes(size) + ", more than any " + what + " stereobs reads (" +
               FormatBytes(max_bytes) + ")");
  RequireMemory(size, what + " '" + path + "'", "free memory, or give a smaller file");
  std::string bytes(size, '\0');
  uint64_t at = 0;
  while (true) {
    // One byte more than the size: a file that grew since fstat is noticed.
    char extra = 0;
    char* to = at < size ? bytes.data() + at : &extra;
    const size_t want = at < size ? static_cast<size_t>(size - at) : 1;
    const ssize_t n = ::read(fd, to, want);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw fail(std::string("reading it failed: ") + std::strerror(errno));
    }
    if (n == 0) break;
    if (at >= size) throw fail("it grew while it was read");
    at += static_cast<uint64_t>(n);
  }
  if (at != size) throw fail("it shrank while it was read");
  return bytes;
}

}  // namespace stereobs
