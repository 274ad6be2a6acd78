// Stopping long work cleanly on SIGINT, SIGTERM and SIGHUP (Ctrl-C, a cluster's time limit, a
// closed terminal): the first signal sets a flag that the work polls between images, so that
// what is finished can be saved; a second signal ends the process at once with status
// 128 + signal. Files are written atomically, so even then no half-written file is left.
//
//   StopOnSignals stop;                       // handlers installed
//   pipeline.Run(&progress, &stop.flag());
//   if (stop.signal()) ...                    // which signal asked to stop, 0 if none
#pragma once

#include <atomic>
#include <string>

namespace stereobs {

class StopOnSignals {
 public:
  StopOnSignals();   // installs the handlers (one StopOnSignals at a time)
  ~StopOnSignals();  // restores the previous ones
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;

  const std::atomic<bool>& flag() const;
  int signal() const;  // the first signal received, 0 if none
  // For a process that ends because it was stopped: the handlers stay installed past this
  // object, so that a second signal while it unwinds and exits still ends it at once with
  // 128 + signal, never by the signal's default action.
  void KeepUntilExit() { keep_ = true; }

 private:
  bool keep_ = false;
};

// "SIGTERM", "SIGINT", ...
std::string SignalName(int signal);

}  // namespace stereobs
