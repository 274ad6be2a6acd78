// An output directory held by one command for the length of its run.
//
// - It is locked (flock on DIR/.stereobs-lock, which also names the holding process): a second
//   run into the same directory is refused, naming the directory and the process.
// - A directory that already holds files is refused unless `force`; with `force`, only one that
//   stereobs wrote (it has the lock file) is replaced, and never before the new output is
//   finished: the new output is built beside it in .NAME.stereobs-new and swapped in by one
//   atomic rename (renameat2 RENAME_EXCHANGE) at Commit. A kill at any moment leaves the old
//   output or the new one, whole.
//
//   OutputDirectory out = OutputDirectory::Open("out/study", force);
//   WriteThings(out.path());        // the staging directory or DIR itself
//   out.Commit();
#pragma once

#include <filesystem>
#include <string>

namespace stereobs::io {

class OutputDirectory {
 public:
  static OutputDirectory Open(const std::string& dir, bool force);
  // An existing output directory, locked, to go on writing in place (a resumed study).
  static OutputDirectory Reopen(const std::string& dir);
  OutputDirectory(OutputDirectory&& other) noexcept;
  OutputDirectory& operator=(OutputDirectory&&) = delete;
  ~OutputDirectory();  // releases the locks; an uncommitted staging directory is kept

  // Where the files go now: DIR, or the staging directory beside it.
  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& final_path() const { return final_; }
  bool staged() const { return path_ != final_; }
  // Puts the output in place (a no-op when written in place) and removes what it replaced.
  void Commit();

 private:
  OutputDirectory() = default;
  std::filesystem::path final_, path_;
  int final_lock_ = -1, staging_lock_ = -1;
};

// The same lock alone, for a command that adds files to an output another command made
// (stereobs report): refused, naming the holder, while a run holds the directory.
class DirectoryLock {
 public:
  static DirectoryLock Acquire(const std::filesystem::path& dir);
  DirectoryLock(DirectoryLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
  DirectoryLock& operator=(DirectoryLock&&) = delete;
  ~DirectoryLock();

 private:
  explicit DirectoryLock(int fd) : fd_(fd) {}
  int fd_;
};

// The name of the lock file in every directory stereobs writes.
inline constexpr const char* kLockFileName = ".stereobs-lock";

}  // namespace stereobs::io
