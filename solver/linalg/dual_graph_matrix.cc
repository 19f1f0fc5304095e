#include "solver/linalg/dual_graph_matrix.h"

#include <stdexcept>

namespace rowflow {

DualGraphMatrix::DualGraphMatrix(const Mesh& mesh) {
  const int n = mesh.num_cells();
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(n + 2 * mesh.num_edges());
  for (int i = 0; i < n; ++i) t.emplace_back(i, i, 1.0);
  edge_cells_.resize(mesh.num_edges());
  for (int j = 0; j < mesh.num_edges(); ++j) {
    edge_cells_[j] = mesh.edge_cells(j);
    if (!mesh.is_boundary_edge(j)) {
      const auto [l, r] = mesh.edge_cells(j);
      t.emplace_back(l, r, 1.0);
      t.emplace_back(r, l, 1.0);
    }
  }
  a_.resize(n, n);
  a_.setFromTriplets(t.begin(), t.end());
  a_.makeCompressed();
  auto index_of = [&](int row, int col) {
    const int* outer = a_.outerIndexPtr();
    const int* inner = a_.innerIndexPtr();
    for (int k = outer[col]; k < outer[col + 1]; ++k)
      if (inner[k] == row) return k;
    throw std::logic_error("DualGraphMatrix: entry outside the pattern");
  };
  diag_index_.resize(n);
  for (int i = 0; i < n; ++i) diag_index_[i] = index_of(i, i);
  offdiag_index_.assign(mesh.num_edges(), {-1, -1});
  for (int j = 0; j < mesh.num_edges(); ++j) {
    if (mesh.is_boundary_edge(j)) continue;
    const auto [l, r] = mesh.edge_cells(j);
    offdiag_index_[j] = {index_of(l, r), index_of(r, l)};
  }
  SetZero();
}

void DualGraphMatrix::SetZero() { std::fill(values(), values() + a_.nonZeros(), 0.0); }

void DualGraphMatrix::AddEdgeCoupling(int j, double c) {
  const auto& o = offdiag_index_[j];
  double* v = values();
  v[diag_index_[edge_cells_[j][0]]] += c;
  v[diag_index_[edge_cells_[j][1]]] += c;
  v[o[0]] -= c;
  v[o[1]] -= c;
}

void DualGraphMatrix::AddDiagonal(int i, double v) { values()[diag_index_[i]] += v; }

void DualGraphMatrix::AssignValues(const DualGraphMatrix& other) {
  if (other.a_.nonZeros() != a_.nonZeros())
    throw std::logic_error("DualGraphMatrix::AssignValues: patterns differ");
  std::copy(other.values(), other.values() + a_.nonZeros(), values());
}

SpdFactorization::SpdFactorization(const DualGraphMatrix& pattern) {
  ldlt_.analyzePattern(pattern.matrix());
}

bool SpdFactorization::Factorize(const DualGraphMatrix& a) {
  ldlt_.factorize(a.matrix());
  ++num_factorizations_;
  return ldlt_.info() == Eigen::Success && (ldlt_.vectorD().array() > 0).all();
}

void SpdFactorization::Solve(const Eigen::VectorXd& rhs, Eigen::VectorXd* x) const {
  *x = ldlt_.solve(rhs);
}

}  // namespace rowflow
