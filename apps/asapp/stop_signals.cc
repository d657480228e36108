#include "stop_signals.h"

#include <csignal>

namespace asapp::cli {
namespace {

std::atomic<bool> g_stop_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the handler's store must be async-signal-safe");

extern "C" void OnStopSignal(int) { g_stop_requested.store(true); }

constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP};
struct sigaction g_previous[sizeof(kStopSignals) / sizeof(kStopSignals[0])];

}  // namespace

StopSignalScope::StopSignalScope() {
  g_stop_requested.store(false);
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;  // blocking reads and writes go on; the solvers poll the flag
  for (std::size_t k = 0; k < sizeof(kStopSignals) / sizeof(kStopSignals[0]); ++k)
    sigaction(kStopSignals[k], &action, &g_previous[k]);
}

StopSignalScope::~StopSignalScope() {
  for (std::size_t k = 0; k < sizeof(kStopSignals) / sizeof(kStopSignals[0]); ++k)
    sigaction(kStopSignals[k], &g_previous[k], nullptr);
}

const std::atomic<bool>* StopSignalScope::Flag() { return &g_stop_requested; }

}  // namespace asapp::cli
