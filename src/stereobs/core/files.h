// Checks on a path before reading it, so that a wrong path is a message naming the path and
// the reason (no such file, a directory, a FIFO, a symbolic link loop, no permission), never a
// raw "filesystem error" or a read that blocks on a pipe.
//
//   RequireRegularFile(path, "background.file.path");   // Error: "... is a directory"
//   const std::string text = ReadRegularFile(path, "configuration file", kMaxTextFileBytes);
#pragma once

#include <cstdint>
#include <string>

namespace stereobs {

// Throws an Error "<what> '<path>': <reason>" unless `path` names a regular file this process
// can read. Returns its size in bytes.
uint64_t RequireRegularFile(const std::string& path, const std::string& what);

// The most a text file the tool reads (a configuration, a display profile, a manifest, a
// results.json) may hold: far beyond any it writes.
inline constexpr uint64_t kMaxTextFileBytes = uint64_t{256} << 20;

// The whole of a regular file of at most `max_bytes`, checked on the descriptor it reads (so a
// path swapped for a FIFO or a device in between cannot block or stream without end), and
// within the memory this process may still allocate. An Error naming `what` and the path
// otherwise, or when the file changes size while it is read.
std::string ReadRegularFile(const std::string& path, const std::string& what, uint64_t max_bytes);

}  // namespace stereobs
