// The GNC stages in rounds of a process executor (see engine/process_gnc_rounds.h).
#include "engine/process_gnc_rounds.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>


namespace asapp {
namespace {

// The stage-test table: one row per robot.
enum StatusColumn : Index { kOpen = 0, kPlainMaxR2, kStage, kBinary, kGradnorm, kStatusColumns };

// A vertex id as two exact doubles and back.
double High(std::uint64_t id) { return static_cast<double>(id >> 32); }
double Low(std::uint64_t id) { return static_cast<double>(id & 0xffffffffu); }
std::uint64_t Id(double high, double low) {
  return (static_cast<std::uint64_t>(high) << 32) | static_cast<std::uint64_t>(low);
}

}  // namespace

ProcessGncRounds::ProcessGncRounds(Agent& agent, const PoseGraph& own_graph, int num_robots, CertificateLink& link)
    : agent_(agent), graph_(own_graph), num_robots_(num_robots), link_(link) {
  agent_.ScheduleRobustStages(kGncRoundsMinSteps, kGncRoundsMaxSteps, kGncRoundsRelativeDecrease);
  agent_.CopyState(&start_);
}

bool ProcessGncRounds::Open() {
  const RobustWeights& w = agent_.robust();
  return link_.Max(w.enabled() && !w.settled() ? 1.0 : 0.0) > 0.0;
}

std::vector<Matrix> ProcessGncRounds::Gather(const Matrix& mine, Index cols) {
  Matrix counts = Matrix::Zero(1, num_robots_);
  counts(0, agent_.robot()) = static_cast<double>(mine.rows());
  link_.Sum(&counts);
  const auto most = static_cast<Index>(counts.maxCoeff());
  std::vector<Matrix> out(static_cast<std::size_t>(num_robots_));
  if (most <= 0) return out;
  Matrix all = Matrix::Zero(most * num_robots_, cols);
  all.middleRows(most * agent_.robot(), mine.rows()) = mine;
  link_.Sum(&all);
  for (int b = 0; b < num_robots_; ++b)
    out[static_cast<std::size_t>(b)] = all.middleRows(most * b, static_cast<Index>(counts(0, b)));
  return out;
}

void ProcessGncRounds::ShareOwnerWeights() {
  std::vector<EdgeWeight> owned;
  agent_.robust().FillMessage(&owned);
  Matrix mine(static_cast<Index>(owned.size()), 5);
  for (std::size_t k = 0; k < owned.size(); ++k) {
    const std::uint64_t i = graph_.id(static_cast<std::size_t>(owned[k].i));
    const std::uint64_t j = graph_.id(static_cast<std::size_t>(owned[k].j));
    mine.row(static_cast<Index>(k)) << High(i), Low(i), High(j), Low(j), owned[k].weight;
  }
  const std::vector<Matrix> all = Gather(mine, 5);
  for (int b : agent_.view().neighbours) {
    const Matrix& rows = all[static_cast<std::size_t>(b)];
    std::vector<EdgeWeight> entries;
    for (Index k = 0; k < rows.rows(); ++k) {
      const long i = graph_.IndexOf(Id(rows(k, 0), rows(k, 1)));
      const long j = graph_.IndexOf(Id(rows(k, 2), rows(k, 3)));
      if (i < 0 || j < 0) continue;  // an edge of the owner and a third robot this graph lacks
      entries.push_back({static_cast<std::uint64_t>(i), static_cast<std::uint64_t>(j), rows(k, 4)});
    }
    // The owner rule refuses an entry only when the sender's graph disagrees with this one (a
    // different partition or edge set): the other end then keeps its last weights, as it
    // would for a refused separator message.
    agent_.TakeOwnerWeights(b, entries);
  }
}

bool ProcessGncRounds::Pass(const RobotObjective& objective, bool converged) {
  const RobustWeights& w = agent_.robust();
  const int me = agent_.robot();
  Matrix status = Matrix::Zero(num_robots_, kStatusColumns);
  status(me, kOpen) = w.enabled() && !w.settled() ? 1.0 : 0.0;
  status(me, kPlainMaxR2) = w.plain_max_r2();
  status(me, kStage) = w.stage();
  status(me, kBinary) = w.binary() ? 1.0 : 0.0;
  status(me, kGradnorm) = converged ? 0.0 : objective.last_gradient_norm();
  link_.Sum(&status);
  if (!(status.col(kOpen).maxCoeff() > 0.0)) return false;  // every robot settled (the same on all)
  ++stats_.passes;
  // What this robot knows of its peers, as GncRounds::PeersOf builds it from the agents.
  TeamResiduals peers;
  for (int b = 0; b < num_robots_; ++b) {
    if (b == me) continue;
    const bool open = status(b, kOpen) > 0.0;
    if (status(b, kPlainMaxR2) < 0.0) {
      peers.all_reported = false;
    } else {
      peers.max_r2 = std::max(peers.max_r2, status(b, kPlainMaxR2));
    }
    if (open) peers.min_open_stage = std::min(peers.min_open_stage, static_cast<int>(status(b, kStage)));
    if (open && !(status(b, kBinary) > 0.0)) peers.peers_binary = false;
  }
  if (!converged)
    for (int b : agent_.view().neighbours) peers.neighbour_gradnorm = std::max(peers.neighbour_gradnorm, status(b, kGradnorm));
  const bool changed = agent_.RobustAfterRound(status(me, kGradnorm), peers, objective.last_neighbour_values());
  if (!(link_.Max(changed ? 1.0 : 0.0) > 0.0)) return false;
  ++stats_.reweighs;
  ShareOwnerWeights();
  agent_.ApplyWeightChanges();
  return true;
}

bool ProcessGncRounds::Settle(const RobotObjective& objective) {
  // As GncRounds::Settle, with one pass more per robot: a robot sees its peers' stage ends of a
  // pass at the next one (they run at once here, one after another there).
  const int bound = kGncRoundsMinSteps + 3 * num_robots_ + 2;
  for (int k = 0; k < bound; ++k)
    if (Pass(objective, /*converged=*/true)) return true;
  return false;
}

bool ProcessGncRounds::Recalibrate(const RobotObjective& objective, bool restart) {
  if (stats_.tried_calibration || Open()) return false;
  stats_.tried_calibration = true;
  const std::vector<double> r2 = agent_.RobustKeptResidualsSq(objective.last_neighbour_values());
  Matrix mine(static_cast<Index>(r2.size()), 1);
  for (std::size_t k = 0; k < r2.size(); ++k) mine(static_cast<Index>(k), 0) = r2[k];
  std::vector<double> kept;
  for (const Matrix& rows : Gather(mine, 1))
    for (Index k = 0; k < rows.rows(); ++k) kept.push_back(rows(k, 0));
  const double threshold = link_.Max(agent_.robust().threshold_sq());
  if (!stats_.Calibrate(std::move(kept), threshold, restart)) return false;
  agent_.SetState(start_);
  agent_.RestartRobust(stats_.calibrated_threshold_sq);
  agent_.ApplyWeightChanges();
  return true;
}

}  // namespace asapp
