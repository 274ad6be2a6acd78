// How much memory the machine can give us, to refuse a volume that cannot fit before trying.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <string>
#include <type_traits>
#include <utility>

namespace stereobs {

// What this process may still allocate: the smallest of MemAvailable (/proc/meminfo), the
// room left under RLIMIT_AS, and the room left under the cgroup's memory limit (v2 or v1).
// 0 when none can be read.
uint64_t AvailableMemoryBytes();

// Throws an Error "<what> needs N of memory, but only M is available; <advice>" when `need`
// exceeds AvailableMemoryBytes().
void RequireMemory(uint64_t need, const std::string& what, const std::string& advice);

// Asks the C library (glibc) to keep freed blocks of up to 64 MiB for reuse instead of
// handing them back to the kernel, which would fault and zero their pages again for the next
// image: a study allocates the same buffers thousands of times. Call once, at start-up.
// False where the C library took neither setting (or is not glibc).
bool KeepFreedMemoryForReuse();

// The most memory this process has held at once (its peak resident set), or 0 when unknown.
uint64_t PeakMemoryBytes();

// "1.5 GiB", "300.0 MiB".
std::string FormatBytes(uint64_t bytes);

// Memory for large arrays read at random (volumes the renderer samples): blocks of 2 MiB and
// more are aligned to 2 MiB and offered to the kernel as huge pages, which spares the address
// translation misses of reads spread over tens of megabytes. Freed blocks of those sizes are
// kept (a few, 1 GiB at most) for the next allocation of the same size, as a study allocates
// the same volumes image after image. Elements are default-initialized (not zeroed) on resize:
// every user writes all it reads.
void* AllocateLarge(size_t bytes);
void FreeLarge(void* p, size_t bytes) noexcept;

template <typename T>
struct LargeAllocator {
  using value_type = T;
  LargeAllocator() = default;
  template <typename U>
  LargeAllocator(const LargeAllocator<U>&) noexcept {}
  T* allocate(size_t n) { return static_cast<T*>(AllocateLarge(n * sizeof(T))); }
  void deallocate(T* p, size_t n) noexcept { FreeLarge(p, n * sizeof(T)); }
  template <typename U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  template <typename U>
  bool operator==(const LargeAllocator<U>&) const noexcept {
    return true;
  }
};

}  // namespace stereobs
