#include "stereobs/core/interrupt.h"

#include <signal.h>
#include <unistd.h>

#include <cstring>

#include "stereobs/core/check.h"

namespace stereobs {
namespace {

constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP};
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
std::atomic<bool> g_installed{false};
struct sigaction g_previous[3];

extern "C" void OnStopSignal(int signal) {
  int expected = 0;
  if (!g_signal.compare_exchange_strong(expected, signal)) _exit(128 + signal);
  g_stop.store(true);
}

}  // namespace

StopOnSignals::StopOnSignals() {
  STEREOBS_CHECK(!g_installed.exchange(true));
  g_stop = false;
  g_signal = 0;
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &action, &g_previous[i]);
}

StopOnSignals::~StopOnSignals() {
  if (!keep_)
    for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &g_previous[i], nullptr);
  g_installed = false;
}

const std::atomic<bool>& StopOnSignals::flag() const { return g_stop; }
int StopOnSignals::signal() const { return g_signal.load(); }

std::string SignalName(int signal) {
  switch (signal) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
    default:
      return "signal " + std::to_string(signal);
  }
}

}  // namespace stereobs
