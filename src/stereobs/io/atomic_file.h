// Files that appear whole or not at all. Every output of stereobs is written under a temporary
// name in the directory of its final name, flushed, synced and closed with each step checked,
// and only then renamed into place: a file with its final name is always complete, whatever
// stops the writer (an error, a full disk, a signal, SIGKILL).
//
//   AtomicFile out("results.json");
//   out.Write(text);
//   out.Commit();          // throws Error if any write, flush or close failed
//
//   WriteAtomically("volume.nii.gz", [&](const std::string& temp) { WriteWith(temp); });
#pragma once

#include <cstdio>
#include <functional>
#include <string>
#include <string_view>

namespace stereobs::io {

// The temporary name for `path`: in the same directory, hidden, unique to this process and
// call, and ending with the final file name so that its extension (.nii.gz) is kept.
std::string TemporaryNameFor(const std::string& path);

// True for the temporary names TemporaryNameFor makes (left behind only by SIGKILL).
bool IsTemporaryName(std::string_view file_name);

class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();  // removes the temporary file unless committed
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void Write(const void* data, size_t bytes);
  void Write(std::string_view text) { Write(text.data(), text.size()); }
  std::FILE* stream() { return file_; }  // for libraries that write to a FILE*
  // Flushes, syncs and closes the temporary file, then renames it to the final name. Throws
  // an Error naming the file and the reason if any step, or any earlier write, failed.
  void Commit();

 private:
  [[noreturn]] void Fail(const std::string& what, int error);
  std::string path_, temp_;
  std::FILE* file_ = nullptr;
};

// For writers that take a path: `write(temp)` writes the temporary file and throws on failure;
// the file is then checked to exist, synced and renamed to `path`. The temporary file is
// removed if anything fails.
void WriteAtomically(const std::string& path, const std::function<void(const std::string&)>& write);

// Writes `text` to `path` atomically.
void WriteTextFile(const std::string& path, std::string_view text);

}  // namespace stereobs::io
