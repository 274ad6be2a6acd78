// Checks on a path before reading it, so that a wrong path is a message naming the path and
// the reason (no such file, a directory, a FIFO, a symbolic link loop, no permission), never a
// raw "filesystem error" or a read that blocks on a pipe.
//
//   RequireRegularFile(path, "background.file.path");   // Error: "... is a directory"
#pragma once

#include <cstdint>
#include <string>

namespace stereobs {

// Throws an Error "<what> '<path>': <reason>" unless `path` names a regular file this process
// can read. Returns its size in bytes.
uint64_t RequireRegularFile(const std::string& path, const std::string& what);

}  // namespace stereobs
