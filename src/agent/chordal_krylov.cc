// The team's chordal initialisation by conjugate gradients (see agent/chordal_krylov.h).
#include "asapp/agent/chordal_krylov.h"

#include <cmath>

namespace asapp {
namespace {

using Vec = DistributedChordal::KrylovVector;

class KrylovTeam {
 public:
  KrylovTeam(const std::vector<DistributedChordal*>& parts, const std::vector<const RobotView*>& views,
             ChordalKrylovStats* stats)
      : parts_(parts), views_(views), stats_(stats) {
    for (const RobotView* v : views) separators_.emplace_back(v->separators.begin(), v->separators.end());
    stats_->messages_sent.assign(parts.size(), 0);
    stats_->bytes_sent.assign(parts.size(), 0);
  }

  /// Every robot hands its separator values of `which` to its neighbours.
  void Exchange(Vec which) {
    ++stats_->exchanges;
    for (std::size_t a = 0; a < parts_.size(); ++a) {
      const Matrix values = parts_[a]->KrylovSeparators(which);
      for (int to : views_[a]->neighbours) {
        parts_[static_cast<std::size_t>(to)]->KrylovNeighbour(static_cast<int>(a), separators_[a], values, which);
        ++stats_->messages_sent[a];
        stats_->bytes_sent[a] += static_cast<std::uint64_t>(values.size()) * sizeof(double);
      }
    }
  }

  DistributedChordal::KrylovSums Start() {
    DistributedChordal::KrylovSums s;
    for (DistributedChordal* p : parts_) Add(p->KrylovStart(), &s);
    return s;
  }
  double Product() {
    double pq = 0.0;
    for (DistributedChordal* p : parts_) pq += p->KrylovProduct();
    return pq;
  }
  DistributedChordal::KrylovSums Update(double alpha) {
    DistributedChordal::KrylovSums s;
    for (DistributedChordal* p : parts_) Add(p->KrylovUpdate(alpha), &s);
    return s;
  }
  void Direction(double beta) {
    for (DistributedChordal* p : parts_) p->KrylovDirection(beta);
  }
  void EndStage() {
    for (DistributedChordal* p : parts_) p->KrylovEndStage();
  }

 private:
  static void Add(const DistributedChordal::KrylovSums& x, DistributedChordal::KrylovSums* s) {
    s->rz += x.rz;
    s->rr += x.rr;
  }

  const std::vector<DistributedChordal*>& parts_;
  const std::vector<const RobotView*>& views_;
  ChordalKrylovStats* stats_;
  std::vector<std::vector<std::uint64_t>> separators_;
};

/// One stage: preconditioned CG from the parts' current values.
void SolveStage(KrylovTeam& team, const ChordalKrylovOptions& options, int* iterations, double* relative) {
  team.Exchange(Vec::kValues);
  DistributedChordal::KrylovSums s = team.Start();
  const double r0 = std::sqrt(s.rr);
  int k = 0;
  while (k < options.max_iterations && s.rr > 0.0 && std::sqrt(s.rr) > options.relative_tol * r0) {
    team.Exchange(Vec::kDirection);
    const double pq = team.Product();
    if (!(pq > 0.0)) break;  // no descent left (round-off at the solution)
    const double rz = s.rz;
    s = team.Update(rz / pq);
    ++k;
    team.Direction(s.rz / rz);
  }
  *iterations = k;
  *relative = r0 > 0.0 ? std::sqrt(s.rr) / r0 : 0.0;
  team.EndStage();
}

}  // namespace

ChordalKrylovStats SolveChordalByKrylov(const std::vector<DistributedChordal*>& parts,
                                        const std::vector<const RobotView*>& views,
                                        const ChordalKrylovOptions& options) {
  ChordalKrylovStats stats;
  KrylovTeam team(parts, views, &stats);
  for (int stage = 0; stage < 2; ++stage)
    SolveStage(team, options, &stats.iterations[stage], &stats.relative_residual[stage]);
  return stats;
}

}  // namespace asapp
