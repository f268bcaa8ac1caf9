// The transition of a chain of n integrators (position, velocity, acceleration, ...) over one step
// h: A_ij = h^(j-i) / (j-i)! for j >= i. The estimators' design (Python, steady_state.py) and their
// per-cycle prediction over a non-nominal step (after lost frames) both use this one formula.
#pragma once

#include <cmath>

namespace parasafe {

// Fills the square matrix A (fixed or dynamic size, already sized n x n).
template <class Matrix>
void fill_integrator_chain(double h, Matrix& A) {
  const int n = static_cast<int>(A.rows());
  A.setIdentity();
  for (int i = 0; i < n; ++i) {
    double factorial = 1.0;
    for (int j = i + 1; j < n; ++j) {
      factorial *= static_cast<double>(j - i);  // (j - i)!, exact in double for any chain used here
      A(i, j) = std::pow(h, j - i) / factorial;
    }
  }
}

}  // namespace parasafe
