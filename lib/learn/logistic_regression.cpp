#include "instamap/learn/logistic_regression.hpp"

#include <algorithm>
#include <numeric>
#include <random>
#include <stdexcept>

#include <Eigen/Cholesky>

namespace instamap::learn {

Standardizer Standardizer::fit(const Eigen::MatrixXd& X) {
  Standardizer s;
  const double n = static_cast<double>(std::max<Eigen::Index>(X.rows(), 1));
  s.mean = X.colwise().sum().transpose() / n;
  s.scale.resize(X.cols());
  for (Eigen::Index c = 0; c < X.cols(); ++c) {
    const double var = (X.col(c).array() - s.mean(c)).square().sum() / n;
    s.scale(c) = var > 1e-24 ? std::sqrt(var) : 1.0;
  }
  return s;
}

Eigen::MatrixXd Standardizer::apply(const Eigen::MatrixXd& X) const {
  return (X.rowwise() - mean.transpose()).array().rowwise() / scale.transpose().array();
}

LogisticModel fitLogistic(const Eigen::MatrixXd& Z, const std::vector<int>& y, const LogisticConfig& c) {
  const Eigen::Index n = Z.rows(), d = Z.cols();
  if (n == 0 || static_cast<std::size_t>(n) != y.size()) throw std::invalid_argument("fitLogistic: sizes differ or empty");
  // Parameters theta = (w, b); the intercept is the last entry, unpenalised.
  Eigen::MatrixXd A(n, d + 1);
  A << Z, Eigen::VectorXd::Ones(n);
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(d + 1), t(n);
  for (Eigen::Index i = 0; i < n; ++i) t(i) = y[static_cast<std::size_t>(i)] ? 1.0 : 0.0;
  Eigen::VectorXd penalty = Eigen::VectorXd::Constant(d + 1, c.l2);
  penalty(d) = 0.0;
  LogisticModel m;
  for (int it = 0; it < c.max_iterations; ++it) {
    const Eigen::VectorXd z = A * theta;
    Eigen::VectorXd p(n), w(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      p(i) = sigmoid(z(i));
      w(i) = std::max(p(i) * (1.0 - p(i)), 1e-12);
    }
    // Newton step on the penalised negative log-likelihood (IRLS).
    const Eigen::VectorXd grad = A.transpose() * (p - t) + penalty.cwiseProduct(theta);
    Eigen::MatrixXd H = A.transpose() * w.asDiagonal() * A;
    H.diagonal() += penalty;
    H.diagonal().array() += 1e-9;  // keeps separable data solvable
    const Eigen::VectorXd step = H.ldlt().solve(grad);
    theta -= step;
    m.iterations = it + 1;
    if (step.norm() < c.tolerance) break;
  }
  m.coefficients = theta.head(d);
  m.intercept = theta(d);
  return m;
}

double rocAuc(const std::vector<double>& scores, const std::vector<int>& labels) {
  std::vector<std::size_t> order(scores.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return scores[a] < scores[b]; });
  // Mid-ranks of tied scores; AUC = (R_pos - n_pos (n_pos + 1) / 2) / (n_pos n_neg).
  double rank_sum = 0.0;
  std::size_t pos = 0;
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j < order.size() && scores[order[j]] == scores[order[i]]) ++j;
    const double mid = 0.5 * static_cast<double>(i + 1 + j);
    for (std::size_t k = i; k < j; ++k)
      if (labels[order[k]]) {
        rank_sum += mid;
        ++pos;
      }
    i = j;
  }
  const std::size_t neg = scores.size() - pos;
  if (pos == 0 || neg == 0) return 0.5;
  const double p = static_cast<double>(pos), q = static_cast<double>(neg);
  return (rank_sum - p * (p + 1.0) / 2.0) / (p * q);
}

CrossValidation crossValidate(const Eigen::MatrixXd& X, const std::vector<int>& y, int folds, const LogisticConfig& c,
                              std::uint64_t seed) {
  const auto n = static_cast<std::size_t>(X.rows());
  if (folds < 2 || n < static_cast<std::size_t>(folds)) throw std::invalid_argument("crossValidate: need at least 2 folds and a sample per fold");
  std::vector<std::size_t> idx(n);
  std::iota(idx.begin(), idx.end(), 0);
  std::mt19937_64 rng(seed);
  for (std::size_t i = n - 1; i > 0; --i) std::swap(idx[i], idx[std::uniform_int_distribution<std::size_t>(0, i)(rng)]);
  std::vector<double> prob(n);
  for (int f = 0; f < folds; ++f) {
    std::vector<std::size_t> train, test;
    for (std::size_t k = 0; k < n; ++k) (static_cast<int>(k % static_cast<std::size_t>(folds)) == f ? test : train).push_back(idx[k]);
    Eigen::MatrixXd Xt(static_cast<Eigen::Index>(train.size()), X.cols());
    std::vector<int> yt;
    for (std::size_t k = 0; k < train.size(); ++k) {
      Xt.row(static_cast<Eigen::Index>(k)) = X.row(static_cast<Eigen::Index>(train[k]));
      yt.push_back(y[train[k]]);
    }
    const Standardizer s = Standardizer::fit(Xt);
    const LogisticModel m = fitLogistic(s.apply(Xt), yt, c);
    for (std::size_t i : test) prob[i] = m.probability(s.apply(Eigen::VectorXd(X.row(static_cast<Eigen::Index>(i)).transpose())));
  }
  CrossValidation cv;
  cv.folds = folds;
  std::size_t right = 0;
  for (std::size_t i = 0; i < n; ++i) right += (prob[i] >= 0.5) == (y[i] != 0);
  cv.accuracy = static_cast<double>(right) / static_cast<double>(n);
  cv.auc = rocAuc(prob, y);
  return cv;
}

}  // namespace instamap::learn
