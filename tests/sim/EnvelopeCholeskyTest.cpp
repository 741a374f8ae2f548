// The deflation's coarse factor (sim/src/EnvelopeCholesky.hpp): E = L L^T stored by envelope, against
// Eigen's dense Cholesky; a matrix that is not positive definite is refused.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <vector>

#include "EnvelopeCholesky.hpp"

using namespace mpscave::sim;

namespace {

/// Lower triangle of a symmetric, diagonally dominant k x k matrix whose rows reach back irregularly
/// (row i to columns i - 1 .. i - reach(i)), as the coarse matrices of aggregates in cell order do; its
/// dense form in `dense`.
std::vector<Eigen::Triplet<double>> irregularBand(int k, Eigen::MatrixXd& dense) {
  std::vector<Eigen::Triplet<double>> lower;
  dense = Eigen::MatrixXd::Zero(k, k);
  for (int i = 0; i < k; ++i)
    for (int j = std::max(0, i - 1 - (i * 7) % 11); j < i; ++j)
      if ((i + 3 * j) % 4 != 0 || j == i - 1) {  // gaps inside the envelope, which fill must fill
        const double v = -1.0 / (1.0 + (i - j));
        dense(i, j) = dense(j, i) = v;
        lower.emplace_back(i, j, v);
      }
  for (int i = 0; i < k; ++i) {
    dense(i, i) = 1.0 + dense.row(i).cwiseAbs().sum();
    lower.emplace_back(i, i, dense(i, i));
  }
  return lower;
}

}  // namespace

TEST(EnvelopeCholesky, SolvesAsTheDenseFactorDoes) {
  Eigen::MatrixXd dense;
  const auto lower = irregularBand(300, dense);
  EnvelopeCholesky e;
  const double work = e.analyse(300, lower);
  EXPECT_GT(work, 0.0);
  ASSERT_TRUE(e.factor(lower));
  const Eigen::VectorXd g = Eigen::VectorXd::LinSpaced(300, -1.0, 2.0).array().sin();
  Eigen::VectorXd x = g;
  e.solveInPlace(x);
  const Eigen::VectorXd expected = dense.llt().solve(g);
  EXPECT_LT((x - expected).norm(), 1e-12 * expected.norm());
  EXPECT_LT((dense * x - g).norm(), 1e-12 * g.norm());
  // Factored again with other values on the same pattern (the next step's): the new solution.
  std::vector<Eigen::Triplet<double>> scaled;
  for (const auto& t : lower) scaled.emplace_back(t.row(), t.col(), 2.0 * t.value());
  ASSERT_TRUE(e.factor(scaled));
  x = g;
  e.solveInPlace(x);
  EXPECT_LT((x - 0.5 * expected).norm(), 1e-12 * expected.norm());
}

TEST(EnvelopeCholesky, WorkIsTheEnvelopesSquaredWidths) {
  // Tridiagonal: every row reaches one column back, half a multiply-add each; a diagonal one, none.
  std::vector<Eigen::Triplet<double>> lower;
  for (int i = 0; i < 10; ++i) {
    lower.emplace_back(i, i, 4.0);
    if (i > 0) lower.emplace_back(i, i - 1, -1.0);
  }
  EnvelopeCholesky e;
  EXPECT_DOUBLE_EQ(e.analyse(10, lower), 4.5);
  std::vector<Eigen::Triplet<double>> diagonal;
  for (int i = 0; i < 10; ++i) diagonal.emplace_back(i, i, 1.0);
  EXPECT_DOUBLE_EQ(e.analyse(10, diagonal), 0.0);
}

TEST(EnvelopeCholesky, RefusesAMatrixThatIsNotPositiveDefinite) {
  // [[1, 2], [2, 1]]: eigenvalues 3 and -1.
  const std::vector<Eigen::Triplet<double>> lower = {{0, 0, 1.0}, {1, 0, 2.0}, {1, 1, 1.0}};
  EnvelopeCholesky e;
  e.analyse(2, lower);
  EXPECT_FALSE(e.factor(lower));
  // A singular one too (a cluster without a Dirichlet particle would give one): [[1, -1], [-1, 1]].
  const std::vector<Eigen::Triplet<double>> singular = {{0, 0, 1.0}, {1, 0, -1.0}, {1, 1, 1.0}};
  e.analyse(2, singular);
  EXPECT_FALSE(e.factor(singular));
}
