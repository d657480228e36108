/// \file
/// Minimal logging without a framework: a level and a replaceable sink.
///
/// The library is silent by default (LogLevel::kSilent); apps raise the level. Messages go to the
/// sink (stderr by default), one line each, already prefixed by the caller (e.g. "[agent 3] ").
#ifndef ASAPP_COMMON_LOGGING_H_
#define ASAPP_COMMON_LOGGING_H_

#include <functional>
#include <string>

namespace asapp {

/// How much a component reports.
enum class LogLevel {
  kSilent = 0,        ///< Nothing but errors returned to the caller.
  kSummary = 1,       ///< Options block and final report.
  kPerIteration = 2,  ///< Progress lines during long runs.
  kDebug = 3,         ///< Everything.
};

/// Receives one finished line (without trailing newline).
using LogSink = std::function<void(LogLevel, const std::string&)>;

/// Sets the process-wide level; messages above it are dropped.
void SetLogLevel(LogLevel level);
/// Returns the process-wide level.
LogLevel GetLogLevel();
/// Replaces the sink; an empty function restores the default (stderr).
void SetLogSink(LogSink sink);
/// Emits `message` if `level` <= the current level. Thread-safe.
void Log(LogLevel level, const std::string& message);

}  // namespace asapp

#endif  // ASAPP_COMMON_LOGGING_H_
