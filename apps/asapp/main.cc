// asapp: one command-line tool for distributed pose graph optimization (docs/INTERFACES.md).
#include <exception>
#include <iostream>

#include "asapp/common/errors.h"
#include "asapp/common/logging.h"
#include "asapp/config.h"
#include "cli_common.h"

namespace {

std::string VersionString() {
  return std::string("asapp ") + ASAPP_VERSION_STRING + " (mpi transport: " + (ASAPP_WITH_MPI ? "built" : "not built") +
         ", lcm transport: " + (ASAPP_WITH_LCM ? "built" : "not built") + ")";
}

}  // namespace

int main(int argc, char** argv) {
  using namespace asapp::cli;
  CLI::App app{"asapp: asynchronous parallel distributed pose graph optimization (ASAPP)"};
  app.require_subcommand(1);
  app.footer(
      "Examples:\n"
      "  asapp solve data/sim5/graph.g2o --robots 5        # 5 robots optimise asynchronously\n"
      "  asapp eval data/tiny_3d.g2o data/tiny_3d.g2o     # cost and gradnorm of an estimate\n"
      "  asapp certify data/tiny_3d.g2o --out out/tiny     # certified global optimum f*\n"
      "  asapp simulate --out data/sim5                    # the paper's 5-robot scenario\n"
      "  asapp bench fig2 --out results/fig2               # the paper's Fig. 2 with baselines\n"
      "Run 'asapp SUBCOMMAND --help' for the options and an example of each subcommand.\n"
      "Exit codes: 0 success, 1 solver failed, 2 bad input or usage, 130 interrupted.");
  app.set_version_flag("--version", VersionString());
  GlobalOptions global;
  app.add_flag("-q,--quiet", global.quiet, "Print only errors and the requested result");
  app.add_flag("-v,--verbose", global.verbose, "Print progress and details");
  app.fallthrough();

  CommandBody body;
  RegisterSolveCommand(app, global, body);
  RegisterEvalCommand(app, global, body);
  RegisterCertifyCommand(app, global, body);
  RegisterSimulateCommand(app, global, body);
  RegisterBenchCommand(app, global, body);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }
  asapp::SetLogLevel(global.quiet     ? asapp::LogLevel::kSilent
                     : global.verbose ? asapp::LogLevel::kPerIteration
                                      : asapp::LogLevel::kSummary);
  try {
    return body ? body() : kExitBadInput;
  } catch (const asapp::InvalidInput& e) {
    std::cerr << "asapp: error: " << e.what() << std::endl;
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "asapp: internal error: " << e.what() << std::endl;
    return kExitSolverFailed;
  }
}
