// Starting another program from an argument vector, never through a shell: no path or value a
// user gives is ever parsed as a command.
//
//   const int status = RunProgram({"/usr/bin/python3", script, dir});
#pragma once

#include <string>
#include <vector>

namespace stereobs {

// Runs argv[0] (an absolute path) with the given arguments, waits for it, and returns its exit
// status, or 128 + N when signal N ended it. Throws Error when it cannot be started.
int RunProgram(const std::vector<std::string>& argv);

}  // namespace stereobs
