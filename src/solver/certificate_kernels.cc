// One robot's share of the certificate (see certificate_kernels.h).
#include "certificate_kernels.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>

#include "asapp/common/check.h"
#include "asapp/problem/sparse_product.h"
#include "certificate_assembler.h"

namespace asapp {
namespace internal {
Index LocalBlock(const LocalProblem& p, std::size_t pose) {
  const auto& own = p.own_poses();
  auto it = std::lower_bound(own.begin(), own.end(), pose);
  if (it != own.end() && *it == pose) return static_cast<Index>(it - own.begin());
  const auto& nbr = p.neighbour_poses();
  auto jt = std::lower_bound(nbr.begin(), nbr.end(), pose);
  ASAPP_CHECK(jt != nbr.end() && *jt == pose) << "pose " << pose << " is neither own nor a neighbour's";
  return p.num_own_poses() + static_cast<Index>(jt - nbr.begin());
}

void RobotEdgeTerms(const LocalProblem& p, const RobotView& v, std::vector<EdgeTerm>* incident_out,
                    std::vector<EdgeTerm>* owned, std::vector<EdgeTerm>* private_local) {
  Measurements incident = v.private_edges;
  incident.insert(incident.end(), v.shared_edges.begin(), v.shared_edges.end());
  std::vector<EdgeTerm> terms = MakeEdgeTerms(incident);
  for (std::size_t e = 0; e < incident.size(); ++e) {
    EdgeTerm& t = terms[e];
    t.i = LocalBlock(p, incident[e].i);
    t.j = LocalBlock(p, incident[e].j);
    const bool shared = e >= v.private_edges.size();
    const Index other = t.i < p.num_own_poses() ? t.j : t.i;
    const int other_robot =
        shared ? v.neighbour_pose_owner[static_cast<std::size_t>(other - p.num_own_poses())] : v.robot;
    if (owned != nullptr && (!shared || v.robot < other_robot)) owned->push_back(t);
    if (private_local != nullptr && !shared) private_local->push_back(t);
  }
  if (incident_out != nullptr) *incident_out = std::move(terms);
}

void RobotLambda(const Matrix& Z, const std::vector<EdgeTerm>& incident, Index own_cols, int d, Matrix* M,
                 Matrix* lambda) {
  Matrix ZQ;
  EdgeCost(Z, incident, d, &ZQ);
  *M = ZQ.leftCols(own_cols);
  ComputeLambdaBlocks(Z.leftCols(own_cols), *M, d, lambda);
}

void CertificateRows(const Matrix& V_a, const Matrix& V_hat, const SparseMatrix& Q_aa, const SparseMatrix& Q_sa,
                     const Matrix& lambda, int d, Matrix* out) {
  MultiplyRight(V_a, Q_aa, out);
  if (V_hat.cols() > 0) out->noalias() += V_hat * Q_sa;
  SubtractLambda(V_a, lambda, d, out);
}

bool FactorCertificateBlock(const SparseMatrix& Q, const Matrix& lambda, int d, double shift, SparseCholesky* factor) {
  const CertificateAssembler assembler(d, Q);
  SparseMatrix A;
  double sigma = shift;
  for (int attempt = 0; attempt < 20; ++attempt, sigma *= 10.0) {
    assembler.Assemble(&lambda, sigma, 0.0, &A);
    if (factor->Factorize(A, nullptr)) return true;
  }
  assembler.Assemble(nullptr, shift, 0.0, &A);
  ASAPP_CHECK(factor->Factorize(A, nullptr)) << "Q_aa + shift I is not positive definite";
  return false;
}

bool FactorShiftedBlock(const SparseMatrix& Q, double delta_relative, SparseCholesky* factor, double* scale,
                        std::string* why) {
  const double top = Q.rows() > 0 ? Q.diagonal().cwiseAbs().maxCoeff() : 0.0;
  *scale = top > 0.0 ? top : 1.0;
  SparseMatrix A = Q;
  const double delta = delta_relative * *scale;
  for (Index k = 0; k < A.rows(); ++k) A.coeffRef(k, k) += delta;
  return factor->Factorize(A, why);
}

Matrix RefineCoarseInverse(const Matrix& UQU, double floor) {
  Matrix E = 0.5 * (UQU + UQU.transpose());
  E.diagonal().array() += floor;
  Eigen::LLT<Matrix> llt(E);
  if (llt.info() == Eigen::Success) return llt.solve(Matrix::Identity(E.rows(), E.cols()));
  return FlooredInverse(E, floor);
}

int RefineCoarseLevels(int levels, int robots, Index rank, Index max_dimension) {
  const Index per_level = std::max<Index>(1, static_cast<Index>(robots) * (rank + 1));
  return static_cast<int>(std::max<Index>(1, std::min<Index>(levels, max_dimension / per_level)));
}

Matrix FlooredInverse(const Matrix& S0, double floor) {
  Eigen::SelfAdjointEigenSolver<Matrix> eig(0.5 * (S0 + S0.transpose()));
  const Vector inverse = eig.eigenvalues().cwiseAbs().cwiseMax(floor).cwiseInverse();
  return eig.eigenvectors() * inverse.asDiagonal() * eig.eigenvectors().transpose();
}

}  // namespace internal
}  // namespace asapp
