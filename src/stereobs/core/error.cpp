#include "stereobs/core/error.h"

#include "stereobs/core/check.h"

namespace stereobs {

std::string SourceLocation::ToString() const {
  if (line > 0) return source + ":" + std::to_string(line);
  return source;
}

void CheckFailed(const char* file, int line, const std::string& what) {
  throw InternalError(std::string(file) + ":" + std::to_string(line) + ": " + what);
}

}  // namespace stereobs
