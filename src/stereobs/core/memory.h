// How much memory the machine can give us, to refuse a volume that cannot fit before trying.
#pragma once

#include <cstdint>
#include <string>

namespace stereobs {

// MemAvailable from /proc/meminfo, or 0 when it cannot be read.
uint64_t AvailableMemoryBytes();

// "1.5 GiB", "300.0 MiB".
std::string FormatBytes(uint64_t bytes);

}  // namespace stereobs
