// Shared pieces of the asapp command-line tool: global flags, exit codes, output helpers.
#ifndef ASAPP_APPS_CLI_COMMON_H_
#define ASAPP_APPS_CLI_COMMON_H_

#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

namespace asapp::cli {

/// Exit codes of docs/INTERFACES.md ("Exit codes").
enum ExitCode : int {
  kExitSuccess = 0,      ///< success, also a run stopped at its time limit
  kExitSolverFailed = 1, ///< the solver failed or diverged (reported)
  kExitBadInput = 2,     ///< bad input or bad usage
  kExitInterrupted = 130 ///< interrupted by Ctrl-C (current solution written)
};

/// Flags every subcommand sees.
struct GlobalOptions {
  bool quiet = false;    ///< Only errors and the requested output.
  bool verbose = false;  ///< Per-iteration progress and debug detail.
};

/// A subcommand's body: returns the process exit code. Exceptions derived from
/// asapp::InvalidInput become exit 2 with their message.
using CommandBody = std::function<int()>;

/// Registers `asapp eval`; the body is stored in `body` when the subcommand is chosen.
void RegisterEvalCommand(CLI::App& app, const GlobalOptions& global, CommandBody& body);
/// Registers `asapp certify` (the centralized certifiably correct solver), like RegisterEvalCommand.
void RegisterCertifyCommand(CLI::App& app, const GlobalOptions& global, CommandBody& body);
/// Registers `asapp solve` (the distributed solve), like RegisterEvalCommand.
void RegisterSolveCommand(CLI::App& app, const GlobalOptions& global, CommandBody& body);
/// Registers `asapp simulate` (the simulated multi-robot scenario), like RegisterEvalCommand.
void RegisterSimulateCommand(CLI::App& app, const GlobalOptions& global, CommandBody& body);
/// Registers `asapp bench fig2|fig3|table1|scale|outliers` (the paper's experiments, scaling, outliers), like RegisterEvalCommand.
void RegisterBenchCommand(CLI::App& app, const GlobalOptions& global, CommandBody& body);

/// Prints a JSON object (pretty, 2 spaces) or `key: value` lines to stdout.
void PrintResult(const nlohmann::json& result, bool as_json);

/// JSON value of a double that is null when not finite.
nlohmann::json JsonNumber(double value);

/// The line both robust commands print when the calibration rule fires but --gnc-calibrate is
/// off: the kept residuals' calibrated threshold against the one used (docs/DESIGN.md).
std::string CalibrationHint(double calibrated_threshold_sq, double threshold_sq);

}  // namespace asapp::cli

#endif  // ASAPP_APPS_CLI_COMMON_H_
