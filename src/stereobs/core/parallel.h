// Threads (oneTBB). Work is split so that each output element is computed by exactly one task
// in a fixed order, which keeps results identical for any thread count.
//
//   ThreadLimit limit(2);                         // for the lifetime of `limit`
//   ParallelFor(0, nz, [&](int64_t k) { ... });   // one task per index
#pragma once

#include <cstdint>
#include <functional>
#include <memory>

namespace stereobs {

// The number of hardware threads.
int HardwareThreads();

// The threads work may use now (under a ThreadLimit, its cap).
int AllowedThreads();

// Caps the threads TBB uses while alive; 0 means all hardware threads.
class ThreadLimit {
 public:
  explicit ThreadLimit(int threads);
  ~ThreadLimit();
  ThreadLimit(const ThreadLimit&) = delete;
  ThreadLimit& operator=(const ThreadLimit&) = delete;
  int threads() const { return threads_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int threads_;
};

// Calls body(i) for every i in [begin, end), in parallel.
void ParallelFor(int64_t begin, int64_t end, const std::function<void(int64_t)>& body);

}  // namespace stereobs
