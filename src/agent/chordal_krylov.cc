// The team's chordal initialisation by conjugate gradients (see agent/chordal_krylov.h).
#include "asapp/agent/chordal_krylov.h"

#include <algorithm>
#include <cmath>

#include "asapp/solver/robot_certificate.h"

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

/// One robot's part, its team reached through a CertificateLink: the same calls as KrylovTeam's,
/// each exchange one link exchange (its separator blocks laid out at its own poses) and each sum
/// one link sum, in the same order on every robot.
class LinkKrylovTeam {
 public:
  LinkKrylovTeam(DistributedChordal& part, const RobotView& view, CertificateLink& link, ChordalKrylovStats* stats)
      : part_(part), view_(view), link_(link), stats_(stats) {
    for (std::uint64_t g : view.separators)
      own_slot_.push_back(static_cast<Index>(std::lower_bound(view.own_poses.begin(), view.own_poses.end(), g) -
                                             view.own_poses.begin()));
    neighbour_poses_.assign(view.neighbour_poses.begin(), view.neighbour_poses.end());
    messages_before_ = link.messages_sent();
    bytes_before_ = link.bytes_sent();
  }

  void Exchange(Vec which) {
    ++stats_->exchanges;
    const Index b = view_.dim + 1;
    const Matrix values = part_.KrylovSeparators(which);
    Matrix V = Matrix::Zero(values.rows(), b * static_cast<Index>(view_.own_poses.size()));
    for (std::size_t k = 0; k < own_slot_.size(); ++k)
      V.middleCols(own_slot_[k] * b, b) = values.middleCols(static_cast<Index>(k) * b, b);
    Matrix V_hat;
    link_.Exchange(V, &V_hat);
    for (int from : view_.neighbours) part_.KrylovNeighbour(from, neighbour_poses_, V_hat, which);
  }
  DistributedChordal::KrylovSums Start() { return Summed(part_.KrylovStart()); }
  double Product() {
    Matrix m(1, 1);
    m(0, 0) = part_.KrylovProduct();
    link_.Sum(&m);
    return m(0, 0);
  }
  DistributedChordal::KrylovSums Update(double alpha) { return Summed(part_.KrylovUpdate(alpha)); }
  void Direction(double beta) { part_.KrylovDirection(beta); }
  void EndStage() { part_.KrylovEndStage(); }
  void Finish() {
    stats_->messages_sent = {link_.messages_sent() - messages_before_};
    stats_->bytes_sent = {link_.bytes_sent() - bytes_before_};
  }

 private:
  DistributedChordal::KrylovSums Summed(const DistributedChordal::KrylovSums& mine) {
    Matrix m(1, 2);
    m << mine.rz, mine.rr;
    link_.Sum(&m);
    DistributedChordal::KrylovSums s;
    s.rz = m(0, 0);
    s.rr = m(0, 1);
    return s;
  }

  DistributedChordal& part_;
  const RobotView& view_;
  CertificateLink& link_;
  ChordalKrylovStats* stats_;
  std::vector<Index> own_slot_;                 // own-pose slot of each separator
  std::vector<std::uint64_t> neighbour_poses_;  // the view's, in the link's V_hat order
  std::uint64_t messages_before_ = 0, bytes_before_ = 0;
};

/// One stage: preconditioned CG from the parts' current values.
template <typename Team>
void SolveStage(Team& team, const ChordalKrylovOptions& options, int* iterations, double* relative) {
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

ChordalKrylovStats SolveChordalOverLink(DistributedChordal& part, const RobotView& view, CertificateLink& link,
                                        const ChordalKrylovOptions& options) {
  ChordalKrylovStats stats;
  LinkKrylovTeam team(part, view, link, &stats);
  for (int stage = 0; stage < 2; ++stage)
    SolveStage(team, options, &stats.iterations[stage], &stats.relative_residual[stage]);
  team.Finish();
  return stats;
}

}  // namespace asapp
