#include "stereobs/core/memory.h"

#include "stereobs/core/error.h"

#include <malloc.h>
#include <sys/mman.h>
#include <sys/resource.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <sstream>
#include <utility>
#include <vector>

namespace stereobs {

namespace {

constexpr size_t kHugePage = size_t{2} << 20;

// Freed large blocks kept for the next allocation of the same size: a study renders thousands
// of volumes of one size, and a block handed back to the kernel costs its page faults and
// zeroing again on the next image. A few blocks and 1 GiB at most are kept.
class BlockCache {
 public:
  void* Take(size_t bytes) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = blocks_.begin(); it != blocks_.end(); ++it)
      if (it->first == bytes) {
        void* p = it->second;
        kept_ -= bytes;
        blocks_.erase(it);
        return p;
      }
    return nullptr;
  }
  bool Keep(void* p, size_t bytes) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (blocks_.size() >= kBlocks || kept_ + bytes > kBytes) return false;
    blocks_.emplace_back(bytes, p);
    kept_ += bytes;
    return true;
  }

 private:
  static constexpr size_t kBlocks = 8, kBytes = size_t{1} << 30;
  std::mutex mutex_;
  std::vector<std::pair<size_t, void*>> blocks_;
  size_t kept_ = 0;
};

BlockCache& Cache() {
  static BlockCache* cache = new BlockCache;  // never destroyed: blocks may be freed at exit
  return *cache;
}

size_t Rounded(size_t bytes) { return (bytes + kHugePage - 1) / kHugePage * kHugePage; }

}  // namespace

void* AllocateLarge(size_t bytes) {
  if (bytes < kHugePage) return ::operator new(bytes);
  const size_t rounded = Rounded(bytes);
  if (void* p = Cache().Take(rounded)) return p;
  void* p = std::aligned_alloc(kHugePage, rounded);
  if (p == nullptr) throw std::bad_alloc();
  madvise(p, rounded, MADV_HUGEPAGE);  // a hint: without huge pages, ordinary ones
  return p;
}

void FreeLarge(void* p, size_t bytes) noexcept {
  if (bytes < kHugePage) {
    ::operator delete(p);
    return;
  }
  try {
    if (Cache().Keep(p, Rounded(bytes))) return;
  } catch (...) {  // no room to note it: hand it back
  }
  std::free(p);
}

namespace {

// The first number in a file, or 0 when it cannot be read or says "max".
uint64_t ReadNumber(const char* path) {
  std::ifstream in(path);
  uint64_t value = 0;
  if (!(in >> value)) return 0;
  return value;
}

// A field "name value [kB]" of a /proc file, in bytes (kB fields scaled), or 0.
uint64_t ReadField(const char* path, const std::string& field, uint64_t unit) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string name;
    uint64_t value = 0;
    if (fields >> name >> value && name == field) return value * unit;
  }
  return 0;
}

uint64_t Headroom(uint64_t limit, uint64_t used) { return limit > used ? limit - used : 1; }

}  // namespace

uint64_t AvailableMemoryBytes() {
  uint64_t available = ReadField("/proc/meminfo", "MemAvailable:", 1024);
  auto take = [&](uint64_t v) {
    if (v > 0 && (available == 0 || v < available)) available = v;
  };
  // The address space this process may still map.
  rlimit as{};
  if (getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY)
    take(Headroom(as.rlim_cur, ReadField("/proc/self/status", "VmSize:", 1024)));
  // The cgroup's limit (v2, then v1); an unlimited cgroup reads "max" or a huge number.
  if (const uint64_t max = ReadNumber("/sys/fs/cgroup/memory.max"); max > 0)
    take(Headroom(max, ReadNumber("/sys/fs/cgroup/memory.current")));
  else if (const uint64_t v1 = ReadNumber("/sys/fs/cgroup/memory/memory.limit_in_bytes");
           v1 > 0 && v1 < (uint64_t{1} << 60))
    take(Headroom(v1, ReadNumber("/sys/fs/cgroup/memory/memory.usage_in_bytes")));
  return available;
}

void RequireMemory(uint64_t need, const std::string& what, const std::string& advice) {
  const uint64_t available = AvailableMemoryBytes();
  if (available > 0 && need > available)
    throw Error(what + " needs " + FormatBytes(need) + " of memory, but only " +
                FormatBytes(available) +
                " is available (the smallest of free memory, RLIMIT_AS and the cgroup's "
                "limit); " +
                advice);
}

bool KeepFreedMemoryForReuse() {
#ifdef __GLIBC__
  // Blocks under 64 MiB from the heap, not mmap, and the heap trimmed only past 256 MiB free.
  return mallopt(M_MMAP_THRESHOLD, 64 << 20) == 1 && mallopt(M_TRIM_THRESHOLD, 256 << 20) == 1;
#else
  return false;
#endif
}

uint64_t PeakMemoryBytes() {
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) != 0) return 0;
  return static_cast<uint64_t>(usage.ru_maxrss) * 1024;  // Linux counts in KiB
}

std::string FormatBytes(uint64_t bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB"};
  double value = static_cast<double>(bytes);
  int unit = 0;
  while (value >= 1024.0 && unit < 5) {
    value /= 1024.0;
    ++unit;
  }
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, unit == 0 ? "%.0f %s" : "%.1f %s", value, units[unit]);
  return buffer;
}

}  // namespace stereobs
