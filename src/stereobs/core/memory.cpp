#include "stereobs/core/memory.h"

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

uint64_t AvailableMemoryBytes() {
  std::ifstream in("/proc/meminfo");
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string name;
    uint64_t kib = 0;
    if (fields >> name >> kib && name == "MemAvailable:") return kib * 1024;
  }
  return 0;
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
