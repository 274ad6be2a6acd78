#include "stereobs/core/files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "stereobs/core/error.h"

namespace stereobs {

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
  if (S_ISDIR(st.st_mode)) throw fail("is a directory, not a file");
  if (S_ISFIFO(st.st_mode)) throw fail("is a FIFO (named pipe), not a regular file");
  if (S_ISSOCK(st.st_mode)) throw fail("is a socket, not a regular file");
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode)) throw fail("is a device, not a regular file");
  if (!S_ISREG(st.st_mode)) throw fail("is not a regular file");
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw fail(std::string("cannot be read: ") + std::strerror(errno));
  ::close(fd);
  return static_cast<uint64_t>(st.st_size);
}

}  // namespace stereobs
