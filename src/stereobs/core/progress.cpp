#include "stereobs/core/progress.h"

#include <unistd.h>

#include <cstdio>

namespace stereobs {
namespace {
std::atomic<bool> g_enabled{false};
}

void ProgressReporter::SetEnabled(bool enabled) { g_enabled = enabled; }

ProgressReporter::ProgressReporter(int64_t total, std::string label)
    : total_(total > 0 ? total : 1),
      label_(std::move(label)),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_),
      active_(g_enabled),
      terminal_(isatty(STDERR_FILENO) != 0) {}

ProgressReporter::~ProgressReporter() { Done(); }

void ProgressReporter::Add(int64_t n) {
  const int64_t done = done_.fetch_add(n) + n;
  if (!active_) return;
  std::unique_lock lock(print_mutex_, std::try_to_lock);
  if (!lock.owns_lock() || finished_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_print_ < (terminal_ ? std::chrono::milliseconds(200) : std::chrono::seconds(5)))
    return;
  last_print_ = now;
  Print(done, false);
}

void ProgressReporter::Done() {
  if (!active_) return;
  std::lock_guard lock(print_mutex_);
  if (finished_) return;
  finished_ = true;
  Print(done_.load(), true);
}

void ProgressReporter::Interrupt() {
  if (!active_ || !terminal_) return;
  std::lock_guard lock(print_mutex_);
  if (!finished_) std::fputs("\n", stderr);
}

void ProgressReporter::Print(int64_t done, bool final) {
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double fraction = static_cast<double>(done) / static_cast<double>(total_);
  const double rate = seconds > 0 ? static_cast<double>(done) / seconds : 0.0;
  const double remaining = rate > 0 ? static_cast<double>(total_ - done) / rate : 0.0;
  if (!terminal_) {
    std::fprintf(stderr,
                 final ? "%s: %.0f%% (%lld/%lld), %.1f/s, took %.0f s\n"
                       : "%s: %.0f%% (%lld/%lld), %.1f/s, about %.0f s left\n",
                 label_.c_str(), 100.0 * fraction, static_cast<long long>(done),
                 static_cast<long long>(total_), rate, final ? seconds : remaining);
    if (!final) std::fflush(stderr);
    return;
  }
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(fraction * kWidth + 0.5);
  std::string bar(static_cast<size_t>(filled < kWidth ? filled : kWidth), '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "\r%s [%s] %3.0f%% %lld/%lld  %.1f/s  %s %.0fs%s", label_.c_str(),
               bar.c_str(), 100.0 * fraction, static_cast<long long>(done),
               static_cast<long long>(total_), rate, final ? "took" : "left",
               final ? seconds : remaining, final ? "\n" : "  ");
  std::fflush(stderr);
}

}  // namespace stereobs
