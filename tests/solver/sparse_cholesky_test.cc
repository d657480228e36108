#include "asapp/solver/sparse_cholesky.h"

#include <gtest/gtest.h>

#include <random>

#include "asapp/problem/connection_laplacian.h"

namespace asapp {
namespace {

constexpr double kTolerance = 1e-10;

SparseMatrix RandomSpd(Index n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Triplet> t;
  for (Index i = 0; i < n; ++i) {
    t.emplace_back(i, i, 4.0 + u(rng));
    if (i + 1 < n) {
      const double v = 0.5 * u(rng);
      t.emplace_back(i, i + 1, v);
      t.emplace_back(i + 1, i, v);
    }
  }
  SparseMatrix A(n, n);
  A.setFromTriplets(t.begin(), t.end());
  return A;
}

TEST(SparseCholesky, SolveMatchesDenseSolve) {
  std::mt19937 rng(42);
  SCOPED_TRACE("seed 42");
  const SparseMatrix A = RandomSpd(30, rng);
  SparseCholesky chol;
  std::string msg;
  ASSERT_TRUE(chol.Factorize(A, &msg)) << msg;
  EXPECT_EQ(chol.rows(), 30);
  EXPECT_GE(chol.FactorNonZeros(), 30u);
  const Matrix B = Matrix::Random(30, 4);
  Matrix X;
  chol.Solve(B, &X);
  EXPECT_LE((Matrix(A) * X - B).norm(), kTolerance * B.norm());
  const Matrix G = Matrix::Random(5, 30);
  Matrix Y;
  chol.SolveRight(G, &Y);
  EXPECT_LE((Y * Matrix(A) - G).norm(), kTolerance * G.norm());
  // Second call with the same shapes reuses the buffers and gives the same answer.
  Matrix Y2 = Y;
  chol.SolveRight(G, &Y2);
  EXPECT_EQ((Y2 - Y).norm(), 0.0);
  // Every rank: the fixed-size direct solve (3..8 rows) and cholmod_solve2 (others) agree with A.
  for (Index k : {1, 2, 3, 4, 6, 7, 8, 9}) {
    const Matrix Gk = Matrix::Random(k, 30);
    Matrix Yk;
    chol.SolveRight(Gk, &Yk);
    EXPECT_LE((Yk * Matrix(A) - Gk).norm(), kTolerance * Gk.norm()) << k << " rows";
  }
}

TEST(SparseCholesky, RejectsIndefiniteMatrix) {
  SparseMatrix A(2, 2);
  A.insert(0, 0) = 1.0;
  A.insert(1, 1) = -1.0;
  SparseCholesky chol;
  std::string msg;
  EXPECT_FALSE(chol.Factorize(A, &msg));
  EXPECT_FALSE(chol.is_factorized());
  EXPECT_NE(msg.find("not positive definite"), std::string::npos) << msg;
}

TEST(SparseCholesky, FactorsRegularisedConnectionLaplacian) {
  // Q of a 3-pose chain is PSD with a (d+1)-dimensional... null space; Q + I is PD.
  Measurements ms(2);
  for (std::size_t k = 0; k < 2; ++k) {
    ms[k].i = k;
    ms[k].j = k + 1;
    ms[k].R = Matrix::Identity(2, 2);
    ms[k].t = Vector::Ones(2);
  }
  SparseMatrix Q = BuildConnectionLaplacian(2, 3, ms);
  SparseMatrix I(Q.rows(), Q.cols());
  I.setIdentity();
  SparseCholesky chol;
  EXPECT_FALSE(chol.Factorize(Q));
  EXPECT_TRUE(chol.Factorize(SparseMatrix(Q + I)));
}

}  // namespace
}  // namespace asapp
