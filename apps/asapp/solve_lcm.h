// `asapp solve --transport lcm`: one robot of a team per process (include/asapp/engine/lcm_executor.h).
#ifndef ASAPP_APPS_SOLVE_LCM_H_
#define ASAPP_APPS_SOLVE_LCM_H_

#include <CLI/CLI.hpp>
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "asapp/engine/solve_options.h"

namespace asapp::cli {

/// The flags only --transport lcm reads.
struct LcmCliFlags {
  std::string url = "udpm://239.255.76.67:7667?ttl=0";  ///< --lcm-url
  std::string team = "asapp";                           ///< --team
  double min_interval = 0.0005;                         ///< --lcm-min-interval
  bool gather = false;                                  ///< --gather
  bool trace_snapshots = false;                         ///< --trace-snapshots
  std::string team_key_file;                            ///< --team-key (or ASAPP_TEAM_KEY_FILE)
};

/// The team key in `path`: its bytes without trailing whitespace, at least 16 of them. Throws
/// InvalidInput naming the file when it cannot be read or is too short; warns when other users
/// may read it.
std::vector<std::uint8_t> ReadTeamKeyFile(const std::string& path);

/// Adds --lcm-url, --team, --lcm-min-interval, --gather, --trace-snapshots to `cmd`.
void AddLcmFlags(CLI::App* cmd, LcmCliFlags* flags);

/// What RunSolveLcm needs of the solve command line besides SolveOptions.
struct LcmSolveInputs {
  std::string graph;      ///< GRAPH (not read with --robot-graph)
  std::string initial;    ///< --initial
  std::string reference;  ///< --reference
  std::string out;        ///< --out
  bool certify = false;   ///< --certify
  bool json = false;      ///< --json
};

/// Runs this process's robot and writes its outputs; returns the exit code.
int RunSolveLcm(const LcmSolveInputs& in, const SolveOptions& options, const LcmCliFlags& flags,
                const std::atomic<bool>* interrupt);

}  // namespace asapp::cli

#endif  // ASAPP_APPS_SOLVE_LCM_H_
