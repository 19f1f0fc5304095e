// Symmetric sparse matrices on the dual graph of a triangulation (one row per
// cell, an off-diagonal pair per interior edge), with the pattern fixed at
// construction so that per-step assembly writes values in place and the
// factorization's symbolic analysis is done once (Eigen SimplicialCholesky:
// analyzePattern once, factorize per step).
#pragma once

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <vector>

#include "solver/mesh/mesh.h"

namespace rowflow {

class DualGraphMatrix {
 public:
  explicit DualGraphMatrix(const Mesh& mesh);

  // Zero all values, keep the pattern.
  void SetZero();
  // Adds c to the edge coupling of interior edge j: +c on both diagonals, -c
  // on both off-diagonals (a graph-Laplacian term, c >= 0 keeps it an M-matrix).
  void AddEdgeCoupling(int j, double c);
  void AddDiagonal(int i, double v);
  // Copies the values of a matrix built on the same mesh (same pattern).
  void AssignValues(const DualGraphMatrix& other);
  double diagonal(int i) const { return values()[diag_index_[i]]; }

  const Eigen::SparseMatrix<double>& matrix() const { return a_; }
  int rows() const { return static_cast<int>(a_.rows()); }
  // The matrix().nonZeros() stored values, in the fixed pattern's order.
  double* values() { return a_.valuePtr(); }
  const double* values() const { return a_.valuePtr(); }

 private:
  Eigen::SparseMatrix<double> a_;  // column-major, compressed, full symmetric storage
  std::vector<int> diag_index_;                  // per cell
  std::vector<std::array<int, 2>> offdiag_index_; // per edge: (l, r) and (r, l); -1 on boundary
  std::vector<std::array<int, 2>> edge_cells_;
};

// Sparse Cholesky (LDL^T) of a DualGraphMatrix: pattern analysed once at
// construction, numeric factorization on Factorize, solves reuse it; the
// same factor serves transposed solves (the matrix is symmetric).
class SpdFactorization {
 public:
  explicit SpdFactorization(const DualGraphMatrix& pattern);
  // Returns false (and keeps the message) when the matrix is not positive
  // definite.
  bool Factorize(const DualGraphMatrix& a);
  void Solve(const Eigen::VectorXd& rhs, Eigen::VectorXd* x) const;
  int num_factorizations() const { return num_factorizations_; }

 private:
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::AMDOrdering<int>> ldlt_;
  int num_factorizations_ = 0;
};

}  // namespace rowflow
