/// \file
/// V Q for a lifted (r-row) dense matrix V and a sparse Q: the product every cost, gradient and
/// local step is built from, with r fixed at compile time for the lifted ranks; and tr(V Q V^T).
#ifndef ASAPP_PROBLEM_SPARSE_PRODUCT_H_
#define ASAPP_PROBLEM_SPARSE_PRODUCT_H_

#include "asapp/common/types.h"

namespace asapp {

/// out = V Q for V dense r x N and Q sparse N x M (column-major, compressed); out is resized.
/// Fixed-size columns for r = 2..6.
void MultiplyRight(const Matrix& V, const SparseMatrix& Q, Matrix* out);

/// <V, V Q> = tr(V Q V^T) for V dense r x N and Q sparse N x N (compressed), without forming V Q.
double QuadraticForm(const Matrix& V, const SparseMatrix& Q);

}  // namespace asapp

#endif  // ASAPP_PROBLEM_SPARSE_PRODUCT_H_
