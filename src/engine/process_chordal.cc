// The chordal start over the certificate link in a process executor (see
// engine/process_chordal.h).
#include "engine/process_chordal.h"

#include <chrono>
#include <stdexcept>

#include "asapp/agent/chordal_krylov.h"
#include "asapp/common/logging.h"
#include "asapp/solver/robot_certificate.h"

namespace asapp {

bool ChordalInRounds(const SolveOptions& options, bool warm_start) {
  return options.executor == ExecutorKind::kMpi && options.init == InitMethod::kChordal && !warm_start &&
         options.chordal_solver != ChordalSolver::kJacobi;
}

bool RunChordalOverLink(TeamCollectives& team, Agent& agent, double* seconds, std::string* error) {
  const auto start = std::chrono::steady_clock::now();
  *seconds = 0.0;
  std::unique_ptr<CertificateLink> link = team.OpenCertificateLink(agent);
  if (!link) return true;  // this executor has no link: the loop's Jacobi steps
  try {
    // Everyone, or nobody (the Jacobi steps of the loop then start every robot).
    if (link->Max(agent.CanSkipAlignmentForKrylov() ? 0.0 : 1.0) > 0.0) return true;
    agent.SkipAlignmentForKrylov();
    const ChordalKrylovStats stats = SolveChordalOverLink(*agent.chordal_part(), agent.view(), *link);
    agent.CountInitTraffic(stats.messages_sent.front(), stats.bytes_sent.front());
    agent.InitStep(0.0);  // takes the finished part's estimate
    if (agent.robot() == 0)
      Log(LogLevel::kPerIteration, "init: chordal by conjugate gradients over the link, " +
                                       std::to_string(stats.iterations[0]) + " + " +
                                       std::to_string(stats.iterations[1]) + " iterations, " +
                                       std::to_string(stats.exchanges) + " exchanges");
  } catch (const std::runtime_error& e) {
    *error = std::string("chordal initialisation over the link failed: ") + e.what();
    return false;
  }
  *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return true;
}

}  // namespace asapp
