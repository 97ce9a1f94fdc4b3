#include "instamap/loop/deformation_graph.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <Eigen/SVD>
#include <ceres/ceres.h>

#include "instamap/core/error.hpp"

namespace instamap::loop {
namespace {

using Params = std::array<double, 12>;  // R row-major, t

struct RotationCost {
  explicit RotationCost(double w) : s_(std::sqrt(w)) {}
  template <typename T>
  bool operator()(const T* x, T* r) const {
    rotationResiduals(x, r);
    for (int i = 0; i < 6; ++i) r[i] *= T(s_);
    return true;
  }
  double s_;
};

/// E_reg for edge (j, k): node j's deformation of g_k against g_k + t_k.
struct RegularisationCost {
  RegularisationCost(const Eigen::Vector3d& gj, const Eigen::Vector3d& gk, double w) : gj_(gj), gk_(gk), s_(std::sqrt(w)) {}
  template <typename T>
  bool operator()(const T* xj, const T* xk, T* r) const {
    T p[3];
    nodeTransform(xj, gj_, gk_, p);
    for (int i = 0; i < 3; ++i) r[i] = T(s_) * (p[i] - (T(gk_[i]) + xk[9 + i]));
    return true;
  }
  Eigen::Vector3d gj_, gk_;
  double s_;
};

/// E_con: the weighted node deformations of the source against its target.
struct ConstraintCost {
  ConstraintCost(const DeformationConstraint& c, std::vector<Eigen::Vector3d> g, double w)
      : c_(c), g_(std::move(g)), s_(std::sqrt(w * c.weight)) {}
  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    T sum[3] = {T(0), T(0), T(0)};
    for (int j = 0; j < c_.binding.count; ++j) {
      const auto J = static_cast<std::size_t>(j);
      T p[3];
      nodeTransform(x[j], g_[J], c_.source, p);
      for (int i = 0; i < 3; ++i) sum[i] += T(static_cast<double>(c_.binding.weight[J])) * p[i];
    }
    for (int i = 0; i < 3; ++i) r[i] = T(s_) * (sum[i] - T(c_.target[i]));
    return true;
  }
  DeformationConstraint c_;
  std::vector<Eigen::Vector3d> g_;
  double s_;
};

Eigen::Matrix3d nearestRotation(const Eigen::Matrix3d& M) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) D(2, 2) = -1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

}  // namespace

DeformationGraph::DeformationGraph(const DeformationGraphConfig& config) : config_(config) {
  if (config.neighbours < 1 || config.neighbours > kMaxNodeNeighbours) {
    throw InputError("deformation graph: neighbours must be in [1, " + std::to_string(kMaxNodeNeighbours) + "]");
  }
}

std::size_t DeformationGraph::nodeCount(std::size_t points) const {
  if (points == 0) return 0;
  const std::size_t per = static_cast<std::size_t>(std::max(1, config_.surfels_per_node));
  const std::size_t n = std::max<std::size_t>(1, points / per);
  return std::min(n, static_cast<std::size_t>(std::max(1, config_.max_nodes)));
}

void DeformationGraph::build(const std::vector<Eigen::Vector3d>& positions, const std::vector<std::int32_t>& times) {
  if (positions.size() != times.size()) throw InputError("deformation graph: positions and times differ in count");
  std::vector<std::size_t> order(positions.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return times[a] < times[b]; });
  nodes_.clear();
  nodes_.reserve(order.size());
  for (const std::size_t i : order) {
    Node n;
    n.position = positions[i];
    n.time = times[i];
    nodes_.push_back(n);
  }
  // Each node to the `neighbours` nodes that follow it in time (so each has
  // about 2k neighbours in all, half before and half after).
  edges_.clear();
  const int N = static_cast<int>(nodes_.size());
  for (int j = 0; j < N; ++j) {
    for (int d = 1; d <= config_.neighbours && j + d < N; ++d) edges_.emplace_back(j, j + d);
  }
}

NodeBinding DeformationGraph::bind(const Eigen::Vector3d& p, std::int32_t time) const {
  NodeBinding b;
  const int N = static_cast<int>(nodes_.size());
  if (N == 0) return b;
  // The window of nodes nearest in time.
  const auto it = std::lower_bound(nodes_.begin(), nodes_.end(), time,
                                   [](const Node& n, std::int32_t t) { return n.time < t; });
  const int centre = static_cast<int>(it - nodes_.begin());
  const int C = std::min(N, std::max(config_.temporal_candidates, config_.neighbours + 1));
  int lo = std::max(0, centre - C / 2);
  const int hi = std::min(N, lo + C);
  lo = std::max(0, hi - C);
  // The k + 1 nearest in space among them (the last one only sets d_max).
  const int k = std::min(config_.neighbours, hi - lo);
  std::array<std::pair<double, int>, kMaxNodeNeighbours + 1> best;
  int found = 0;
  for (int j = lo; j < hi; ++j) {
    const double d = (nodes_[static_cast<std::size_t>(j)].position - p).norm();
    if (found < k + 1) {
      best[static_cast<std::size_t>(found++)] = {d, j};
      std::sort(best.begin(), best.begin() + found);
    } else if (d < best[static_cast<std::size_t>(k)].first) {
      best[static_cast<std::size_t>(k)] = {d, j};
      std::sort(best.begin(), best.begin() + found);
    }
  }
  const int used = std::min(k, found);
  const double d_max = found > k ? best[static_cast<std::size_t>(k)].first : best[static_cast<std::size_t>(used - 1)].first * 1.5 + 1e-9;
  double sum = 0.0;
  std::array<double, kMaxNodeNeighbours> w{};
  for (int j = 0; j < used; ++j) {
    const double x = d_max > 0.0 ? 1.0 - best[static_cast<std::size_t>(j)].first / d_max : 1.0;
    w[static_cast<std::size_t>(j)] = x * x;
    sum += w[static_cast<std::size_t>(j)];
  }
  b.count = used;
  for (int j = 0; j < used; ++j) {
    const auto J = static_cast<std::size_t>(j);
    b.node[J] = best[J].second;
    // All equally far (d_max = d_k): equal weights.
    b.weight[J] = static_cast<float>(sum > 1e-12 ? w[J] / sum : 1.0 / used);
  }
  return b;
}

Eigen::Vector3d DeformationGraph::deform(const Eigen::Vector3d& p, const NodeBinding& b) const {
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  for (int j = 0; j < b.count; ++j) {
    const Node& n = nodes_[static_cast<std::size_t>(b.node[static_cast<std::size_t>(j)])];
    out += static_cast<double>(b.weight[static_cast<std::size_t>(j)]) * (n.R * (p - n.position) + n.position + n.t);
  }
  return b.count ? out : p;
}

Eigen::Vector3d DeformationGraph::deformNormal(const Eigen::Vector3d& n, const NodeBinding& b) const {
  if (b.count == 0) return n;
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  for (int j = 0; j < b.count; ++j) {
    const Node& node = nodes_[static_cast<std::size_t>(b.node[static_cast<std::size_t>(j)])];
    out += static_cast<double>(b.weight[static_cast<std::size_t>(j)]) * (node.R.inverse().transpose() * n);
  }
  const double len = out.norm();
  return len > 1e-12 ? Eigen::Vector3d(out / len) : n;
}

Pose DeformationGraph::deformPose(const Pose& T, const NodeBinding& b) const {
  if (b.count == 0) return T;
  Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
  for (int j = 0; j < b.count; ++j) {
    const Node& node = nodes_[static_cast<std::size_t>(b.node[static_cast<std::size_t>(j)])];
    R += static_cast<double>(b.weight[static_cast<std::size_t>(j)]) * node.R;
  }
  Pose out = Pose::Identity();
  out.linear() = nearestRotation(R) * T.linear();
  out.translation() = deform(T.translation(), b);
  return out;
}

DeformationSolve DeformationGraph::optimise(const std::vector<DeformationConstraint>& constraints) {
  DeformationSolve s;
  if (nodes_.empty() || constraints.empty()) return s;
  const std::size_t N = nodes_.size();
  std::vector<Params> x(N);
  for (std::size_t j = 0; j < N; ++j) {
    const Node& n = nodes_[j];
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) x[j][static_cast<std::size_t>(3 * r + c)] = n.R(r, c);
      x[j][static_cast<std::size_t>(9 + r)] = n.t[r];
    }
  }
  auto meanError = [&](double* max_error) {
    double sum = 0.0, mx = 0.0;
    for (const auto& c : constraints) {
      const double e = (deform(c.source, c.binding) - c.target).norm();
      sum += e;
      mx = std::max(mx, e);
    }
    if (max_error) *max_error = mx;
    return sum / static_cast<double>(constraints.size());
  };
  s.mean_error_before = meanError(nullptr);

  ceres::Problem::Options po;
  ceres::Problem problem(po);
  for (const auto& c : constraints) {
    if (c.binding.count == 0) continue;
    auto* f = new ceres::DynamicAutoDiffCostFunction<ConstraintCost, 4>([&] {
      std::vector<Eigen::Vector3d> g;
      for (int j = 0; j < c.binding.count; ++j) g.push_back(nodes_[static_cast<std::size_t>(c.binding.node[static_cast<std::size_t>(j)])].position);
      return new ConstraintCost(c, std::move(g), config_.w_con);
    }());
    std::vector<double*> blocks;
    for (int j = 0; j < c.binding.count; ++j) {
      const auto J = static_cast<std::size_t>(c.binding.node[static_cast<std::size_t>(j)]);
      f->AddParameterBlock(12);
      blocks.push_back(x[J].data());
    }
    f->SetNumResiduals(3);
    problem.AddResidualBlock(f, nullptr, blocks);  // Ceres owns the cost functions
  }
  for (std::size_t j = 0; j < N; ++j) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RotationCost, 6, 12>(new RotationCost(config_.w_rot)),
                             nullptr, x[j].data());
  }
  for (const auto& [j, k] : edges_) {
    const auto J = static_cast<std::size_t>(j), K = static_cast<std::size_t>(k);
    // Both directions (Sumner Eq. 5 sums over ordered neighbour pairs).
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RegularisationCost, 3, 12, 12>(
                                 new RegularisationCost(nodes_[J].position, nodes_[K].position, config_.w_reg)),
                             nullptr, x[J].data(), x[K].data());
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RegularisationCost, 3, 12, 12>(
                                 new RegularisationCost(nodes_[K].position, nodes_[J].position, config_.w_reg)),
                             nullptr, x[K].data(), x[J].data());
  }
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  o.max_num_iterations = config_.iterations;
  o.num_threads = 1;  // the mapper's OpenMP threads own the cores
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(o, &problem, &summary);
  s.iterations = static_cast<int>(summary.iterations.size());
  s.solved = summary.IsSolutionUsable();
  s.cost_before = summary.initial_cost;
  s.cost_after = summary.final_cost;
  if (s.solved) {
    for (std::size_t j = 0; j < N; ++j) {
      Node& n = nodes_[j];
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) n.R(r, c) = x[j][static_cast<std::size_t>(3 * r + c)];
        n.t[r] = x[j][static_cast<std::size_t>(9 + r)];
      }
    }
  }
  s.mean_error_after = meanError(&s.max_error_after);
  return s;
}

}  // namespace instamap::loop
