#include <gtest/gtest.h>

#include <random>

#include "instamap/learn/logistic_regression.hpp"

using namespace instamap::learn;

namespace {

/// Samples with p(y = 1 | x) = sigmoid(2 x0 - x1 + 0.5).
void makeData(int n, Eigen::MatrixXd& X, std::vector<int>& y, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  X.resize(n, 2);
  y.clear();
  for (int i = 0; i < n; ++i) {
    X(i, 0) = g(rng);
    X(i, 1) = g(rng);
    y.push_back(u(rng) < sigmoid(2 * X(i, 0) - X(i, 1) + 0.5) ? 1 : 0);
  }
}

}  // namespace

TEST(LogisticRegression, SigmoidIsStableAtBothEnds) {
  EXPECT_DOUBLE_EQ(sigmoid(0.0), 0.5);
  EXPECT_NEAR(sigmoid(800.0), 1.0, 1e-15);
  EXPECT_NEAR(sigmoid(-800.0), 0.0, 1e-300);
  EXPECT_NEAR(sigmoid(2.0) + sigmoid(-2.0), 1.0, 1e-15);
}

TEST(LogisticRegression, NewtonRecoversTheGeneratingModel) {
  Eigen::MatrixXd X;
  std::vector<int> y;
  makeData(20000, X, y, 3);
  LogisticConfig c;
  c.l2 = 0.0;
  const LogisticModel m = fitLogistic(X, y, c);
  EXPECT_NEAR(m.coefficients(0), 2.0, 0.1);
  EXPECT_NEAR(m.coefficients(1), -1.0, 0.08);
  EXPECT_NEAR(m.intercept, 0.5, 0.08);
  EXPECT_LT(m.iterations, 20);
}

TEST(LogisticRegression, OptimumHasZeroPenalisedGradient) {
  Eigen::MatrixXd X;
  std::vector<int> y;
  makeData(300, X, y, 5);
  LogisticConfig c;
  c.l2 = 3.0;
  const LogisticModel m = fitLogistic(X, y, c);
  Eigen::Vector2d gw = c.l2 * m.coefficients;
  double gb = 0.0;
  for (int i = 0; i < 300; ++i) {
    const double r = m.probability(X.row(i).transpose()) - y[static_cast<std::size_t>(i)];
    gw += r * X.row(i).transpose();
    gb += r;
  }
  EXPECT_LT(gw.norm(), 1e-8);
  EXPECT_LT(std::abs(gb), 1e-8);  // the intercept is not penalised
  // A stronger penalty shrinks the coefficients.
  c.l2 = 300.0;
  EXPECT_LT(fitLogistic(X, y, c).coefficients.norm(), m.coefficients.norm());
}

TEST(LogisticRegression, SeparableDataStaysFinite) {
  Eigen::MatrixXd X(4, 1);
  X << -2, -1, 1, 2;
  const LogisticModel m = fitLogistic(X, {0, 0, 1, 1}, {});
  EXPECT_TRUE(m.coefficients.allFinite());
  EXPECT_GT(m.probability(Eigen::VectorXd::Constant(1, 2.0)), 0.5);
  EXPECT_THROW(fitLogistic(X, {0, 1}, {}), std::invalid_argument);
}

TEST(LogisticRegression, StandardizerAndAuc) {
  Eigen::MatrixXd X(3, 2);
  X << 1, 5, 2, 5, 3, 5;
  const Standardizer s = Standardizer::fit(X);
  EXPECT_DOUBLE_EQ(s.mean(0), 2.0);
  EXPECT_NEAR(s.scale(0), std::sqrt(2.0 / 3.0), 1e-12);
  EXPECT_DOUBLE_EQ(s.scale(1), 1.0);  // constant feature
  EXPECT_NEAR(s.apply(X).col(0).sum(), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(rocAuc({0.1, 0.4, 0.35, 0.8}, {0, 0, 1, 1}), 0.75);
  EXPECT_DOUBLE_EQ(rocAuc({0.5, 0.5}, {0, 1}), 0.5);   // a tie counts half
  EXPECT_DOUBLE_EQ(rocAuc({0.1, 0.2}, {1, 1}), 0.5);   // one class only
  EXPECT_DOUBLE_EQ(rocAuc({0.1, 0.9}, {0, 1}), 1.0);
}

TEST(LogisticRegression, CrossValidationIsReproducibleAndInformative) {
  Eigen::MatrixXd X;
  std::vector<int> y;
  makeData(2000, X, y, 9);
  const CrossValidation a = crossValidate(X, y, 5, {}, 1), b = crossValidate(X, y, 5, {}, 1);
  EXPECT_DOUBLE_EQ(a.accuracy, b.accuracy);
  EXPECT_DOUBLE_EQ(a.auc, b.auc);
  EXPECT_GT(a.auc, 0.8);
  // Labels unrelated to the features: chance level.
  std::vector<int> shuffled = y;
  std::mt19937 rng(2);
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  EXPECT_LT(crossValidate(X, shuffled, 5, {}, 1).auc, 0.6);
}
