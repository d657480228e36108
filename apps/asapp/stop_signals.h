// Stopping a run from outside: SIGINT (Ctrl-C), SIGTERM (kill, a scheduler, mpirun) and SIGHUP (a
// closed terminal or ssh session) all mean "stop now and write the current solution" (exit 130,
// docs/INTERFACES.md "Exit codes").
#ifndef ASAPP_APPS_STOP_SIGNALS_H_
#define ASAPP_APPS_STOP_SIGNALS_H_

#include <atomic>

namespace asapp::cli {

/// While alive, SIGINT, SIGTERM and SIGHUP only set a flag (async-signal-safe: one lock-free
/// atomic store); the destructor restores the handlers that were there before. One scope at a
/// time: the flag is process-wide.
class StopSignalScope {
 public:
  /// Clears the flag and installs the handlers.
  StopSignalScope();
  ~StopSignalScope();
  StopSignalScope(const StopSignalScope&) = delete;
  StopSignalScope& operator=(const StopSignalScope&) = delete;

  /// The flag the solvers poll; true once one of the signals arrived.
  static const std::atomic<bool>* Flag();
  static bool Requested() { return Flag()->load(); }
};

}  // namespace asapp::cli

#endif  // ASAPP_APPS_STOP_SIGNALS_H_
