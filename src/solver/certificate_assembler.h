// Private to src/solver: fast assembly of Q - Lambda + diagonal shifts in one fixed sparsity
// pattern (Q's plus full (d+1) x (d+1) diagonal blocks), so that one CHOLMOD analysis serves every
// matrix of that form: the preconditioners Q + delta I and S(X) + delta I, and the certificate's
// S + sigma I.
#ifndef ASAPP_SRC_SOLVER_CERTIFICATE_ASSEMBLER_H_
#define ASAPP_SRC_SOLVER_CERTIFICATE_ASSEMBLER_H_

#include <vector>

#include "asapp/common/types.h"

namespace asapp {
namespace internal {

/// Assembles Q - Lambda + shift I + relative_shift Diag(Q) (see file comment).
class CertificateAssembler {
 public:
  /// Q is (d+1)n square, symmetric (full storage), compressed; it is copied.
  CertificateAssembler(int d, const SparseMatrix& Q);

  /// The fixed pattern, holding Q's values (explicit zeros where Q has none).
  const SparseMatrix& pattern() const { return pattern_; }

  /// *A = Q - Lambda + shift I + relative_shift Diag(Q); `lambda` is d x dn or null (Lambda = 0).
  /// A keeps the fixed pattern (reallocated only on first use).
  void Assemble(const Matrix* lambda, double shift, double relative_shift, SparseMatrix* A) const;

 private:
  int d_ = 0;
  SparseMatrix pattern_;
  std::vector<Index> lambda_index_;    // storage index of each Lambda entry (k, a, b), k-major
  std::vector<Index> diagonal_index_;  // storage index of each diagonal entry
};

}  // namespace internal
}  // namespace asapp

#endif  // ASAPP_SRC_SOLVER_CERTIFICATE_ASSEMBLER_H_
