// Errors a user can fix: a bad configuration value, a missing file, a volume too large for
// memory. The message says what was wrong, where (file and line when there is one), and what
// would be valid. The command line prints it and exits with a non-zero status.
#pragma once

#include <stdexcept>
#include <string>

namespace stereobs {

// Where a value came from: a file and line, a command-line argument, or the built-in default.
struct SourceLocation {
  std::string source;  // file path, "--set", or "default"
  int line = 0;        // 1-based; 0 when the source has no lines

  std::string ToString() const;  // "study.toml:12", "--set volume.size=64", "default"
};

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
  Error(const SourceLocation& where, const std::string& message)
      : std::runtime_error(where.ToString() + ": " + message) {}
};

}  // namespace stereobs
