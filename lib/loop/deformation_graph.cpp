#include "instamap/loop/deformation_graph.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>

#include <Eigen/SVD>
#include <ceres/ceres.h>

#include "instamap/core/error.hpp"
#include "instamap/util/simd.hpp"
#include "node_binding_kernel.hpp"

namespace instamap::loop {
namespace {

using Params = std::array<double, 12>;  // R row-major, t

/// E_rot of one node (6 residuals, one 12-parameter block).
class RotationCost final : public ceres::SizedCostFunction<6, 12> {
public:
  explicit RotationCost(double w) : s_(std::sqrt(w)) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    rotationResiduals(x[0], r);
    for (int i = 0; i < 6; ++i) r[i] *= s_;
    if (J && J[0]) {
      rotationJacobian(x[0], J[0]);
      for (int i = 0; i < 72; ++i) J[0][i] *= s_;
    }
    return true;
  }

private:
  double s_;
};

/// E_reg for edge (j, k): node j's deformation of g_k against g_k + t_k
/// (linear in the parameters).
class RegularisationCost final : public ceres::SizedCostFunction<3, 12, 12> {
public:
  RegularisationCost(const Eigen::Vector3d& gj, const Eigen::Vector3d& gk, double w) : gj_(gj), gk_(gk), s_(std::sqrt(w)) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    double p[3];
    nodeTransform(x[0], gj_, gk_, p);
    for (int i = 0; i < 3; ++i) r[i] = s_ * (p[i] - (gk_[i] + x[1][9 + i]));
    if (J && J[0]) {
      nodeTransformJacobian(gj_, gk_, J[0]);
      for (int i = 0; i < 36; ++i) J[0][i] *= s_;
    }
    if (J && J[1]) {
      std::fill(J[1], J[1] + 36, 0.0);
      for (int a = 0; a < 3; ++a) J[1][12 * a + 9 + a] = -s_;
    }
    return true;
  }

private:
  Eigen::Vector3d gj_, gk_;
  double s_;
};

/// E_con: the weighted node deformations of the source against its target
/// (linear in the parameters; one 12-parameter block per influencing node).
class ConstraintCost final : public ceres::CostFunction {
public:
  ConstraintCost(const DeformationConstraint& c, const std::vector<DeformationGraph::Node>& nodes, double w)
      : c_(c), s_(std::sqrt(w * c.weight)) {
    set_num_residuals(3);
    for (int j = 0; j < c.binding.count; ++j) {
      mutable_parameter_block_sizes()->push_back(12);
      g_.push_back(nodes[static_cast<std::size_t>(c.binding.node[static_cast<std::size_t>(j)])].position);
    }
  }
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    double sum[3] = {0.0, 0.0, 0.0};
    for (int j = 0; j < c_.binding.count; ++j) {
      const auto J_ = static_cast<std::size_t>(j);
      const double w = static_cast<double>(c_.binding.weight[J_]);
      double p[3];
      nodeTransform(x[j], g_[J_], c_.source, p);
      for (int i = 0; i < 3; ++i) sum[i] += w * p[i];
      if (J && J[j]) {
        nodeTransformJacobian(g_[J_], c_.source, J[j]);
        for (int i = 0; i < 36; ++i) J[j][i] *= s_ * w;
      }
    }
    for (int i = 0; i < 3; ++i) r[i] = s_ * (sum[i] - c_.target[i]);
    return true;
  }

private:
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

/// The binding of a point whose `found` nearest nodes (squared distances,
/// ascending) are best[0..found), k of them used (bind()'s second half).
NodeBinding bindingOf(const std::pair<float, int>* best, int found, int k) {
  NodeBinding b;
  // Weights (1 - d / d_max)^2, normalised: in single precision, as the
  // squared distances and the weights themselves are, with one division
  // for d_max and one for the sum.
  std::array<float, kMaxNodeNeighbours + 1> dist{};
  for (int j = 0; j < found; ++j) dist[static_cast<std::size_t>(j)] = std::sqrt(best[static_cast<std::size_t>(j)].first);
  const int used = std::min(k, found);
  const float d_max = found > k ? dist[static_cast<std::size_t>(k)] : dist[static_cast<std::size_t>(used - 1)] * 1.5f + 1e-9f;
  const float inv_d_max = d_max > 0.0f ? 1.0f / d_max : 0.0f;
  float sum = 0.0f;
  std::array<float, kMaxNodeNeighbours> w{};
  for (int j = 0; j < used; ++j) {
    const float x = 1.0f - dist[static_cast<std::size_t>(j)] * inv_d_max;
    w[static_cast<std::size_t>(j)] = x * x;
    sum += w[static_cast<std::size_t>(j)];
  }
  b.count = used;
  // All equally far (d_max = d_k): equal weights.
  const bool equal = !(sum > 1e-12f);
  const float inv_sum = equal ? 0.0f : 1.0f / sum;
  for (int j = 0; j < used; ++j) {
    const auto J = static_cast<std::size_t>(j);
    b.node[J] = best[J].second;
    b.weight[J] = equal ? 1.0f / static_cast<float>(used) : w[J] * inv_sum;
  }
  return b;
}

}  // namespace

void nodeTransformJacobian(const Eigen::Vector3d& g, const Eigen::Vector3d& v, double* J) {
  const Eigen::Vector3d d = v - g;
  std::fill(J, J + 36, 0.0);
  for (int a = 0; a < 3; ++a) {
    for (int c = 0; c < 3; ++c) J[12 * a + 3 * a + c] = d[c];
    J[12 * a + 9 + a] = 1.0;
  }
}

void rotationJacobian(const double* x, double* J) {
  std::fill(J, J + 72, 0.0);
  // Residual (i, j) = c_i . c_j with c_i[r] = x[3r + i].
  const int pairs[6][2] = {{0, 1}, {0, 2}, {1, 2}, {0, 0}, {1, 1}, {2, 2}};
  for (int k = 0; k < 6; ++k) {
    const int i = pairs[k][0], j = pairs[k][1];
    for (int r = 0; r < 3; ++r) {
      J[12 * k + 3 * r + i] += x[3 * r + j];
      J[12 * k + 3 * r + j] += x[3 * r + i];
    }
  }
}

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
  // The window of nodes nearest in time, per time stamp between the first
  // and the last node's (times outside clamp to the ends).
  window_first_.clear();
  window_width_ = 0;
  const int Nn = static_cast<int>(nodes_.size());
  if (Nn > 0) {
    first_time_ = nodes_.front().time;
    const std::int32_t last = nodes_.back().time;
    const int C = std::min(Nn, std::max(config_.temporal_candidates, config_.neighbours + 1));
    window_width_ = C;  // every window holds C nodes
    window_first_.reserve(static_cast<std::size_t>(last - first_time_) + 1);
    int start = 0;  // first node with time >= t
    for (std::int64_t t = first_time_; t <= last; ++t) {
      while (start < Nn && nodes_[static_cast<std::size_t>(start)].time < t) ++start;
      int lo = start, hi = start;  // grown towards whichever side is nearer in time
      while (hi - lo < C) {
        if (lo == 0) {
          ++hi;
        } else if (hi == Nn) {
          --lo;
        } else {
          const std::int64_t dl = t - nodes_[static_cast<std::size_t>(lo - 1)].time;
          const std::int64_t dh = nodes_[static_cast<std::size_t>(hi)].time - t;
          if (dh <= dl) ++hi; else --lo;
        }
      }
      window_first_.push_back(lo);
    }
  }
  gx_.resize(nodes_.size());
  gy_.resize(nodes_.size());
  gz_.resize(nodes_.size());
  for (std::size_t j = 0; j < nodes_.size(); ++j) {
    gx_[j] = static_cast<float>(nodes_[j].position.x());
    gy_[j] = static_cast<float>(nodes_[j].position.y());
    gz_[j] = static_cast<float>(nodes_[j].position.z());
  }
  updateAffine();
  // Each node to the `neighbours` nodes that follow it in time (so each has
  // about 2k neighbours in all, half before and half after).
  edges_.clear();
  const int N = static_cast<int>(nodes_.size());
  for (int j = 0; j < N; ++j) {
    for (int d = 1; d <= config_.neighbours && j + d < N; ++d) edges_.emplace_back(j, j + d);
  }
}

std::pair<int, int> DeformationGraph::window(std::int32_t time) const {
  if (window_first_.empty()) return {0, 0};
  const std::int64_t i = std::clamp<std::int64_t>(static_cast<std::int64_t>(time) - first_time_, 0,
                                                  static_cast<std::int64_t>(window_first_.size()) - 1);
  const int lo = window_first_[static_cast<std::size_t>(i)];
  return {lo, lo + window_width_};
}

NodeBinding DeformationGraph::bind(const Eigen::Vector3d& p, std::int32_t time) const {
  const int N = static_cast<int>(nodes_.size());
  if (N == 0) return {};
  const auto [lo, hi] = window(time);
  // The k + 1 nearest in space among them (the last one only sets d_max).
  // Squared distances first, in single precision over the contiguous
  // window (vectorised), then a sorted insertion of the nearest.
  const int k = std::min(config_.neighbours, hi - lo);
  const float px = static_cast<float>(p.x()), py = static_cast<float>(p.y()), pz = static_cast<float>(p.z());
  constexpr int kChunk = 64;
  std::array<float, kChunk> d2;
  std::array<std::pair<float, int>, kMaxNodeNeighbours + 1> best;  // ascending distance
  int found = 0;
  for (int start = lo; start < hi; start += kChunk) {
    const int m = std::min(kChunk, hi - start);
    const float* gx = gx_.data() + start;
    const float* gy = gy_.data() + start;
    const float* gz = gz_.data() + start;
    for (int j = 0; j < m; ++j) {
      const float dx = gx[j] - px, dy = gy[j] - py, dz = gz[j] - pz;
      d2[static_cast<std::size_t>(j)] = dx * dx + dy * dy + dz * dz;
    }
    for (int j = 0; j < m; ++j) {
      const float d = d2[static_cast<std::size_t>(j)];
      if (found == k + 1 && d >= best[static_cast<std::size_t>(k)].first) continue;
      int at = found < k + 1 ? found++ : k;  // insertion into the sorted list
      while (at > 0 && best[static_cast<std::size_t>(at - 1)].first > d) {
        best[static_cast<std::size_t>(at)] = best[static_cast<std::size_t>(at - 1)];
        --at;
      }
      best[static_cast<std::size_t>(at)] = {d, start + j};
    }
  }
  return bindingOf(best.data(), found, k);
}

void DeformationGraph::bindMany(const float* xyz, const std::int32_t* time, std::size_t points,
                                const std::uint32_t* index, std::size_t count, NodeBinding* out) const {
  auto bindOne = [&](std::size_t q) {  // the scalar code: tails and non-finite points
    const std::size_t i = index[q];
    out[q] = bind(Eigen::Vector3f(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]).cast<double>(), time[i]);
  };
  if (nodes_.empty() || !simd::enabled() || points > static_cast<std::size_t>(INT32_MAX / 3)) {
    for (std::size_t q = 0; q < count; ++q) bindOne(q);
    return;
  }
  const int C = window_width_;
  const int k = std::min(config_.neighbours, C);
  const int keep = std::min(C, k + 1);  // bind()'s `found`
  const int used = std::min(k, keep);
  detail::NodeWindows w;
  w.gx = gx_.data();
  w.gy = gy_.data();
  w.gz = gz_.data();
  w.first = window_first_.data();
  w.first_time = first_time_;
  w.stamps = static_cast<std::int32_t>(window_first_.size());
  w.width = C;
  w.keep = keep;
  w.k = k;
  // In chunks whose results fit on the stack (no allocation per call).
  constexpr std::size_t kChunk = 256;
  std::array<float, kChunk * (kMaxNodeNeighbours + 1)> weight;
  std::array<std::int32_t, kChunk * (kMaxNodeNeighbours + 1)> node;
  for (std::size_t q0 = 0; q0 < count; q0 += kChunk) {
    const std::size_t m = std::min(kChunk, count - q0);
    const std::size_t done = detail::nearestNodesSimd(w, xyz, time, index + q0, m, weight.data(), node.data());
    for (std::size_t q = 0; q < done; ++q) {
      const std::size_t e = q * static_cast<std::size_t>(keep);
      bool complete = true;
      for (int s = 0; s < keep; ++s) complete = complete && node[e + static_cast<std::size_t>(s)] >= 0;
      if (!complete) {  // a non-finite position
        bindOne(q0 + q);
        continue;
      }
      NodeBinding& b = out[q0 + q];
      b = NodeBinding{};
      b.count = used;
      std::copy_n(node.data() + e, used, b.node.begin());
      std::copy_n(weight.data() + e, used, b.weight.begin());
    }
    for (std::size_t q = done; q < m; ++q) bindOne(q0 + q);
  }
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
    out += static_cast<double>(b.weight[static_cast<std::size_t>(j)]) * (node.normal_matrix * n);
  }
  const double len = out.norm();
  return len > 1e-12 ? Eigen::Vector3d(out / len) : n;
}

void DeformationGraph::deformSurfel(Eigen::Vector3f& position, Eigen::Vector3f& normal, const NodeBinding& b) const {
  if (b.count == 0) return;
  Eigen::Matrix3f A = Eigen::Matrix3f::Zero(), Nm = Eigen::Matrix3f::Zero();
  Eigen::Vector3f c = Eigen::Vector3f::Zero();
  for (int j = 0; j < b.count; ++j) {
    const AffineF& f = affine_[static_cast<std::size_t>(b.node[static_cast<std::size_t>(j)])];
    const float w = b.weight[static_cast<std::size_t>(j)];
    A += w * f.A;
    Nm += w * f.N;
    c += w * f.c;
  }
  position = A * position + c;
  const Eigen::Vector3f n = Nm * normal;
  const float len = n.norm();
  if (len > 1e-12f) normal = n / len;
}

void DeformationGraph::updateAffine() {
  affine_.resize(nodes_.size());
  for (std::size_t j = 0; j < nodes_.size(); ++j) {
    const Node& n = nodes_[j];
    affine_[j].A = n.R.cast<float>();
    affine_[j].N = n.normal_matrix.cast<float>();
    affine_[j].c = (n.position + n.t - n.R * n.position).cast<float>();
  }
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

DeformationSolve DeformationGraph::optimise(const std::vector<DeformationConstraint>& constraints, int iterations,
                                            double initial_radius) {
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
    auto* f = new ConstraintCost(c, nodes_, config_.w_con);
    std::vector<double*> blocks;
    for (int j = 0; j < c.binding.count; ++j) {
      blocks.push_back(x[static_cast<std::size_t>(c.binding.node[static_cast<std::size_t>(j)])].data());
    }
    problem.AddResidualBlock(f, nullptr, blocks);  // Ceres owns the cost functions
  }
  for (std::size_t j = 0; j < N; ++j) {
    problem.AddResidualBlock(new RotationCost(config_.w_rot), nullptr, x[j].data());
  }
  for (const auto& [j, k] : edges_) {
    const auto J = static_cast<std::size_t>(j), K = static_cast<std::size_t>(k);
    // Both directions (Sumner Eq. 5 sums over ordered neighbour pairs).
    problem.AddResidualBlock(new RegularisationCost(nodes_[J].position, nodes_[K].position, config_.w_reg), nullptr,
                             x[J].data(), x[K].data());
    problem.AddResidualBlock(new RegularisationCost(nodes_[K].position, nodes_[J].position, config_.w_reg), nullptr,
                             x[K].data(), x[J].data());
  }
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  // Eigen's sparse Cholesky: 102-106 ms against SuiteSparse's 183-207 ms
  // (wall clock; its CPU time 120-141 ms) on BM_DeformationGraphSolve here.
  o.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  o.max_num_iterations = iterations > 0 ? iterations : config_.iterations;
  if (initial_radius > 0.0) o.initial_trust_region_radius = initial_radius;
  o.num_threads = 1;  // the mapper's OpenMP threads own the cores
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(o, &problem, &summary);
  s.iterations = static_cast<int>(summary.iterations.size());
  s.solved = summary.IsSolutionUsable();
  s.cost_before = summary.initial_cost;
  s.cost_after = summary.final_cost;
  s.converged = summary.termination_type == ceres::CONVERGENCE;
  if (!summary.iterations.empty()) s.trust_region_radius = summary.iterations.back().trust_region_radius;
  if (s.solved) {
    for (std::size_t j = 0; j < N; ++j) {
      Node& n = nodes_[j];
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) n.R(r, c) = x[j][static_cast<std::size_t>(3 * r + c)];
        n.t[r] = x[j][static_cast<std::size_t>(9 + r)];
      }
      const double det = n.R.determinant();
      n.normal_matrix = std::abs(det) > 1e-9 ? Eigen::Matrix3d(n.R.inverse().transpose()) : Eigen::Matrix3d::Identity();
    }
    updateAffine();
  }
  s.mean_error_after = meanError(&s.max_error_after);
  return s;
}

}  // namespace instamap::loop
