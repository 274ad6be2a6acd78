// Progress of long work: done/total, rate, time remaining. On a terminal, a bar redrawn in
// place; otherwise (a batch job's log) one plain line every few seconds, so that a log shows
// how far a run got. Silent until the command line enables it. Thread safe.
//
//   ProgressReporter progress(nz, "generating volume");
//   ParallelFor(0, nz, [&](int64_t k) { ...; progress.Add(1); });
//   progress.Done();
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace stereobs {

class ProgressReporter {
 public:
  ProgressReporter(int64_t total, std::string label);
  ~ProgressReporter();
  ProgressReporter(const ProgressReporter&) = delete;
  ProgressReporter& operator=(const ProgressReporter&) = delete;

  void Add(int64_t n);
  void Done();
  // Ends the bar's line on a terminal, so that other output can follow; the bar resumes.
  void Interrupt();

  int64_t done() const { return done_.load(); }
  int64_t total() const { return total_; }

  // Off by default; the command line turns it on.
  static void SetEnabled(bool enabled);

 private:
  void Print(int64_t done, bool final);

  int64_t total_;
  std::string label_;
  std::atomic<int64_t> done_{0};
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_print_;
  std::mutex print_mutex_;
  bool active_;
  bool terminal_;
  bool finished_ = false;
};

}  // namespace stereobs
