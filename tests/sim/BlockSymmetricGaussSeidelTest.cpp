// The symmetric Gauss-Seidel preconditioner's coloured sweeps (sim/src/BlockSymmetricGaussSeidel.hpp):
// with chunks that couple only to their neighbours, M^-1 r is the Gauss-Seidel of the whole matrix with
// its rows in the order even chunks, then odd chunks (no coupling dropped); where chunks would couple
// further, the blocks are used instead. The sweeps keep a_ij / a_ii in float: the reference is the
// Gauss-Seidel of the matrix so rounded, to 1e-12.
#include <gtest/gtest.h>

#include <Eigen/SparseCore>
#include <vector>

#include "BlockSymmetricGaussSeidel.hpp"
#include "SparseKernels.hpp"

using namespace mpscave::sim;

namespace {

using Matrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;

/// 5-point Laplacian on an n x n grid (rows couple to +-1 and +-n), diagonal 4.5: symmetric positive
/// definite, with optional extra couplings (i, j, value) added symmetrically.
Matrix poisson(int n, const std::vector<Eigen::Triplet<double>>& extra = {}) {
  std::vector<Eigen::Triplet<double>> t;
  auto id = [n](int i, int j) { return i * n + j; };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      t.emplace_back(id(i, j), id(i, j), 4.5 + 0.01 * ((i * 7 + j * 3) % 5));
      if (i > 0) t.emplace_back(id(i, j), id(i - 1, j), -1.0);
      if (i < n - 1) t.emplace_back(id(i, j), id(i + 1, j), -1.0);
      if (j > 0) t.emplace_back(id(i, j), id(i, j - 1), -1.0);
      if (j < n - 1) t.emplace_back(id(i, j), id(i, j + 1), -1.0);
    }
  for (const auto& e : extra) {
    t.push_back(e);
    t.emplace_back(e.col(), e.row(), e.value());
  }
  Matrix a(n * n, n * n);
  a.setFromTriplets(t.begin(), t.end());
  a.makeCompressed();
  return a;
}

/// Symmetric Gauss-Seidel z = (D + U)^-1 D (D + L)^-1 r with L, U the couplings to rows before and after
/// in the order `sequence` (a permutation of the rows), one row at a time: the reference.
Eigen::VectorXd referenceSweeps(const Matrix& a, const std::vector<int>& sequence, const Eigen::VectorXd& r) {
  const int n = static_cast<int>(a.rows());
  std::vector<int> position(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) position[static_cast<std::size_t>(sequence[static_cast<std::size_t>(k)])] = k;
  Eigen::VectorXd z = Eigen::VectorXd::Zero(n);
  auto diagonal = [&](int i) { return a.coeff(i, i); };
  for (int k = 0; k < n; ++k) {
    const int i = sequence[static_cast<std::size_t>(k)];
    double s = r[i];
    for (Matrix::InnerIterator it(a, i); it; ++it)
      if (position[static_cast<std::size_t>(it.col())] < k) s -= it.value() * z[it.col()];
    z[i] = s / diagonal(i);
  }
  for (int k = n - 1; k >= 0; --k) {
    const int i = sequence[static_cast<std::size_t>(k)];
    double s = 0.0;
    for (Matrix::InnerIterator it(a, i); it; ++it)
      if (position[static_cast<std::size_t>(it.col())] > k) s += it.value() * z[it.col()];
    z[i] -= s / diagonal(i);
  }
  return z;
}

/// The matrix whose Gauss-Seidel the preconditioner is: A with each coupling a_ij replaced by a_ii times
/// a_ij / a_ii rounded to float, as the sweeps store it.
Matrix asPreconditioned(Matrix a) {
  for (int i = 0; i < a.outerSize(); ++i) {
    const double diagonal = a.coeff(i, i);
    for (Matrix::InnerIterator it(a, i); it; ++it)
      if (it.col() != i) it.valueRef() = diagonal * static_cast<float>(it.value() / diagonal);
  }
  return a;
}

Eigen::VectorXd applied(const BlockSymmetricGaussSeidel& m, const Eigen::VectorXd& r) {
  Eigen::VectorXd z = Eigen::VectorXd::Zero(r.size());
  m.apply(r, z);
  return z;
}

}  // namespace

TEST(BlockSymmetricGaussSeidel, ColouredSweepsAreTheGaussSeidelOfTheReorderedMatrix) {
  // 10,000 rows in four chunks of 25 grid lines: each couples only to the lines next to it.
  const Matrix a = poisson(100);
  const Eigen::VectorXd r = Eigen::VectorXd::LinSpaced(a.rows(), -1.0, 2.0).array().sin();
  BlockSymmetricGaussSeidel m;
  m.compute(a, 1, 4);
  ASSERT_TRUE(m.coloured());
  std::vector<int> start, sequence;
  splitRows(static_cast<int>(a.rows()), 4, start);
  for (int colour = 0; colour < 2; ++colour)
    for (int c = colour; c < 4; c += 2)
      for (int i = start[static_cast<std::size_t>(c)]; i < start[static_cast<std::size_t>(c) + 1]; ++i)
        sequence.push_back(i);
  const Eigen::VectorXd expected = referenceSweeps(asPreconditioned(a), sequence, r);
  EXPECT_LT((applied(m, r) - expected).norm(), 1e-12 * expected.norm());
  // The couplings in float move it from the Gauss-Seidel of A itself by float's rounding only.
  const Eigen::VectorXd exact = referenceSweeps(a, sequence, r);
  EXPECT_LT((exact - expected).norm(), 1e-6 * exact.norm());
  // Not the row order's Gauss-Seidel, nor the blocks' (both differ from it by far more than rounding).
  std::vector<int> inOrder(static_cast<std::size_t>(a.rows()));
  for (int i = 0; i < a.rows(); ++i) inOrder[static_cast<std::size_t>(i)] = i;
  EXPECT_GT((referenceSweeps(a, inOrder, r) - exact).norm(), 1e-3 * exact.norm());
}

TEST(BlockSymmetricGaussSeidel, ChunksCoupledFurtherFallBackToTheBlocks) {
  // A coupling from the first chunk to the last one: the colouring would miss it, so the blocks serve
  // (one block here: the Gauss-Seidel in row order).
  const Matrix a = poisson(100, {{0, 9999, -0.5}});
  const Eigen::VectorXd r = Eigen::VectorXd::LinSpaced(a.rows(), -1.0, 2.0).array().cos();
  BlockSymmetricGaussSeidel m;
  m.compute(a, 1, 4);
  EXPECT_FALSE(m.coloured());
  std::vector<int> inOrder(static_cast<std::size_t>(a.rows()));
  for (int i = 0; i < a.rows(); ++i) inOrder[static_cast<std::size_t>(i)] = i;
  const Eigen::VectorXd expected = referenceSweeps(asPreconditioned(a), inOrder, r);
  EXPECT_LT((applied(m, r) - expected).norm(), 1e-12 * expected.norm());
  // Fewer than four chunks are never coloured (no two chunks of one colour to run in parallel).
  const Matrix plain = poisson(100);
  m.compute(plain, 1, 2);
  EXPECT_FALSE(m.coloured());
}
