#pragma once
/// L2-regularised logistic regression fitted by Newton's method (IRLS) on
/// standardised features, with the tools to judge it: ROC AUC and k-fold
/// cross-validation. Small dense problems (tens of features, thousands of
/// samples).
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace instamap::learn {

inline double sigmoid(double z) { return z >= 0 ? 1.0 / (1.0 + std::exp(-z)) : std::exp(z) / (1.0 + std::exp(z)); }

/// Per-feature mean and scale (standard deviation; 1 for constant features).
struct Standardizer {
  Eigen::VectorXd mean, scale;
  static Standardizer fit(const Eigen::MatrixXd& X);  ///< rows = samples
  Eigen::VectorXd apply(const Eigen::VectorXd& x) const { return (x - mean).cwiseQuotient(scale); }
  Eigen::MatrixXd apply(const Eigen::MatrixXd& X) const;
};

struct LogisticConfig {
  double l2 = 1.0;           ///< penalty lambda/2 |w|^2 on the coefficients (not the intercept)
  int max_iterations = 100;  ///< Newton steps
  double tolerance = 1e-10;  ///< stop when the step's norm falls below this
};

struct LogisticModel {
  Eigen::VectorXd coefficients;
  double intercept = 0.0;
  int iterations = 0;
  double probability(const Eigen::VectorXd& z) const { return sigmoid(coefficients.dot(z) + intercept); }
};

/// Fits on standardised rows Z with labels y in {0, 1}. Throws
/// std::invalid_argument for mismatched sizes or an empty problem.
LogisticModel fitLogistic(const Eigen::MatrixXd& Z, const std::vector<int>& y, const LogisticConfig& config = {});

/// Area under the ROC curve (Mann-Whitney U, ties counted half); 0.5 when
/// one class is absent.
double rocAuc(const std::vector<double>& scores, const std::vector<int>& labels);

struct CrossValidation {
  int folds = 0;
  double accuracy = 0.0;  ///< at p >= 0.5, over all held-out samples
  double auc = 0.0;       ///< of all held-out probabilities together
};

/// k-fold cross-validation on raw features X (standardised inside each
/// training fold); folds by a seeded shuffle, so the result is reproducible.
CrossValidation crossValidate(const Eigen::MatrixXd& X, const std::vector<int>& y, int folds,
                              const LogisticConfig& config, std::uint64_t seed);

}  // namespace instamap::learn
