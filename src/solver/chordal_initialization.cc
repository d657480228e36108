#include "asapp/solver/chordal_initialization.h"

#include <numeric>

#include "asapp/common/check.h"
#include "cholmod_factor.h"
#include "lifted_kernels.h"

namespace asapp {
namespace {

// Index of each pose among the non-anchor ("free") poses, -1 for anchors. The anchor of a
// connected component of the measurement graph is its smallest pose index.
std::vector<Index> FreeIndices(std::size_t n, const Measurements& ms, Index* num_free) {
  std::vector<std::size_t> parent(n);
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  auto find = [&parent](std::size_t k) {
    while (parent[k] != k) k = parent[k] = parent[parent[k]];
    return k;
  };
  for (const RelativeMeasurement& m : ms) {
    const std::size_t a = find(m.i), b = find(m.j);
    // Keep the smaller index as the root, so each root is its component's anchor.
    if (a < b) parent[b] = a;
    else if (b < a) parent[a] = b;
  }
  std::vector<Index> free(n, -1);
  Index count = 0;
  for (std::size_t k = 0; k < n; ++k)
    if (find(k) != k) free[k] = count++;
  *num_free = count;
  return free;
}

void CheckMeasurements(int d, std::size_t n, const Measurements& ms) {
  ASAPP_CHECK(d == 2 || d == 3) << "dimension must be 2 or 3, got " << d;
  for (const RelativeMeasurement& m : ms) {
    ASAPP_CHECK(m.i < n && m.j < n && m.i != m.j) << "measurement (" << m.i << ", " << m.j << ") out of range for "
                                                  << n << " poses";
    ASAPP_CHECK(m.R.rows() == d && m.R.cols() == d && m.t.size() == d) << "measurement of the wrong dimension";
  }
}

// Solves A Z = B for the sparse SPD matrix A given by triplets; A is (b m) square with blocks of b.
bool SolveSparse(Index size, int block, std::vector<Triplet>& triplets, const Matrix& B, Matrix* Z,
                 std::string* message) {
  SparseMatrix A(size, size);
  A.setFromTriplets(triplets.begin(), triplets.end());
  A.makeCompressed();
  internal::CholmodFactor factor;
  if (!factor.Analyze(A, block, message) || !factor.Factorize(A, message)) return false;
  factor.Solve(B, Z);
  return true;
}

}  // namespace

std::optional<std::vector<Matrix>> ChordalRotations(int d, std::size_t n, const Measurements& ms,
                                                    std::string* message) {
  CheckMeasurements(d, n, ms);
  Index nf = 0;
  const std::vector<Index> free = FreeIndices(n, ms, &nf);
  std::vector<Matrix> rotations(n, Matrix::Identity(d, d));
  if (nf == 0) return rotations;
  // Laplacian blocks over the free poses, and the right-hand side -L_fa I from anchored neighbours.
  std::vector<Triplet> triplets;
  triplets.reserve(ms.size() * static_cast<std::size_t>(2 * d + 2 * d * d));
  Matrix B = Matrix::Zero(d * nf, d);
  for (const RelativeMeasurement& m : ms) {
    const Index fi = free[m.i], fj = free[m.j];
    for (int a = 0; a < d; ++a) {
      if (fi >= 0) triplets.emplace_back(fi * d + a, fi * d + a, m.kappa);
      if (fj >= 0) triplets.emplace_back(fj * d + a, fj * d + a, m.kappa);
    }
    if (fi >= 0 && fj >= 0) {
      for (int a = 0; a < d; ++a)
        for (int b = 0; b < d; ++b) {
          triplets.emplace_back(fi * d + a, fj * d + b, -m.kappa * m.R(a, b));
          triplets.emplace_back(fj * d + b, fi * d + a, -m.kappa * m.R(a, b));
        }
    } else if (fj >= 0) {  // i is an anchor (R_i = I): -L_ji I = kappa Rtilde^T
      B.middleRows(fj * d, d) += m.kappa * m.R.transpose();
    } else if (fi >= 0) {  // j is an anchor: -L_ij I = kappa Rtilde
      B.middleRows(fi * d, d) += m.kappa * m.R;
    }
  }
  Matrix Z;
  if (!SolveSparse(d * nf, d, triplets, B, &Z, message)) {
    if (message) *message = "chordal rotations: " + *message;
    return std::nullopt;
  }
  for (std::size_t k = 0; k < n; ++k)
    if (free[k] >= 0) rotations[k] = internal::NearestRotation(Z.middleRows(free[k] * d, d).transpose());
  return rotations;
}

std::optional<Poses> TranslationsForRotations(int d, std::size_t n, const Measurements& ms,
                                              const std::vector<Matrix>& rotations, std::string* message) {
  CheckMeasurements(d, n, ms);
  ASAPP_CHECK(rotations.size() == n) << "need one rotation per pose";
  Index nf = 0;
  const std::vector<Index> free = FreeIndices(n, ms, &nf);
  Poses poses(n);
  for (std::size_t k = 0; k < n; ++k) poses[k] = Pose{rotations[k], Vector::Zero(d)};
  if (nf == 0) return poses;
  std::vector<Triplet> triplets;
  triplets.reserve(ms.size() * 4);
  Matrix B = Matrix::Zero(nf, d);
  for (const RelativeMeasurement& m : ms) {
    const Index fi = free[m.i], fj = free[m.j];
    const Vector c = m.tau * (rotations[m.i] * m.t);
    if (fi >= 0) {
      triplets.emplace_back(fi, fi, m.tau);
      B.row(fi) -= c.transpose();
    }
    if (fj >= 0) {
      triplets.emplace_back(fj, fj, m.tau);
      B.row(fj) += c.transpose();
    }
    if (fi >= 0 && fj >= 0) {
      triplets.emplace_back(fi, fj, -m.tau);
      triplets.emplace_back(fj, fi, -m.tau);
    }
  }
  Matrix T;
  if (!SolveSparse(nf, 1, triplets, B, &T, message)) {
    if (message) *message = "chordal translations: " + *message;
    return std::nullopt;
  }
  for (std::size_t k = 0; k < n; ++k)
    if (free[k] >= 0) poses[k].t = T.row(free[k]).transpose();
  return poses;
}

std::optional<Poses> ChordalInitialization(int d, std::size_t n, const Measurements& ms, std::string* message) {
  const std::optional<std::vector<Matrix>> rotations = ChordalRotations(d, n, ms, message);
  if (!rotations) return std::nullopt;
  return TranslationsForRotations(d, n, ms, *rotations, message);
}

}  // namespace asapp
