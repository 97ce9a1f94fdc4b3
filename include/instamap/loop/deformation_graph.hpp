#pragma once
/// Embedded deformation graph (Sumner, Schmid, Pauly, "Embedded Deformation
/// for Shape Manipulation", SIGGRAPH 2007), as ElasticFusion uses it for its
/// loops (Whelan et al., IJRR 2016, Sec. 4):
/// - nodes are sampled from the map's surfels in the order of their time
///   stamps; each node j has a position g_j, a rotation R_j and a translation
///   t_j (identity at first) and is connected to its neighbours in that order;
/// - a point v with time stamp t is influenced by the k nodes nearest to it in
///   space among the nodes nearest to it in time, so that two surfaces at the
///   same place but mapped at different times (the two sides of a loop) move
///   independently;
/// - the deformed point is phi(v) = sum_j w_j (R_j (v - g_j) + g_j + t_j)
///   (Sumner Eq. 1; ElasticFusion Eq. 11), normals n' = sum_j w_j R_j^-T n
///   (Eq. 12), with w_j = (1 - |v - g_j| / d_max)^2 normalised, d_max the
///   distance to the (k+1)-th nearest node (Sumner Eq. 3);
/// - the nodes minimise E = w_rot E_rot + w_reg E_reg + w_con E_con
///   (ElasticFusion Eqs. 14-17: E_rot keeps each R_j a rotation, E_reg keeps
///   neighbouring nodes' deformations consistent, E_con moves constraint
///   sources onto their targets), solved by Ceres (sparse normal Cholesky,
///   Levenberg-Marquardt; analytic derivatives, checked against Ceres'
///   automatic ones in the tests).
#include <array>
#include <utility>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "instamap/core/pose.hpp"

namespace instamap::loop {

constexpr int kMaxNodeNeighbours = 8;

struct DeformationGraphConfig {
  int surfels_per_node = 5000;    ///< one node per this many surfels (ElasticFusion's density), [1, 10000000]
  int max_nodes = 1000;           ///< cap on the number of nodes, [2, 100000]
  int neighbours = 4;             ///< k: nodes influencing a point, and graph neighbours per node, [1, 8]
  int temporal_candidates = 16;   ///< nodes nearest in time among which a point's k nearest in space are chosen, [2, 10000]
  double w_rot = 1.0;             ///< weight of E_rot, (0, 1e6]
  double w_reg = 10.0;            ///< weight of E_reg, (0, 1e6]
  double w_con = 100.0;           ///< weight of E_con, (0, 1e6]
  int iterations = 4;             ///< Levenberg-Marquardt iterations, [1, 1000]
};

/// The nodes that move one point, and how much (weights sum to 1).
struct NodeBinding {
  std::array<std::int32_t, kMaxNodeNeighbours> node{};
  std::array<float, kMaxNodeNeighbours> weight{};
  int count = 0;
};

/// E_con term: source should move to target.
struct DeformationConstraint {
  Eigen::Vector3d source = Eigen::Vector3d::Zero();
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  NodeBinding binding;
  double weight = 1.0;  ///< multiplies w_con (pins may weigh differently from loop pairs)
};

struct DeformationSolve {
  double mean_error_before = 0.0, mean_error_after = 0.0;  ///< mean |phi(source) - target| (metres)
  double max_error_after = 0.0;
  int iterations = 0;   ///< Levenberg-Marquardt iterations run
  bool solved = false;  ///< Ceres reported a usable solution
  bool converged = false;  ///< Ceres stopped on a tolerance before the iteration limit
  double trust_region_radius = 0.0;  ///< Levenberg-Marquardt's radius at the end (to continue the solve)
  double cost_before = 0.0, cost_after = 0.0;  ///< E at the start and the end
};

class DeformationGraph {
public:
  struct Node {
    Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< g_j
    std::int32_t time = 0;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    Eigen::Matrix3d normal_matrix = Eigen::Matrix3d::Identity();  ///< R^-T, for normals
  };

  explicit DeformationGraph(const DeformationGraphConfig& config = {});

  /// How many nodes a map of `points` surfels gets (>= 1 when points > 0).
  std::size_t nodeCount(std::size_t points) const;

  /// Builds the graph from node candidates (positions with time stamps, any
  /// order; typically every n-th surfel): nodes are ordered by time (stable),
  /// each connected to its `neighbours` nearest in that order; every node
  /// starts at the identity deformation.
  void build(const std::vector<Eigen::Vector3d>& positions, const std::vector<std::int32_t>& times);

  /// The nodes that influence a point at p with time stamp `time`.
  NodeBinding bind(const Eigen::Vector3d& p, std::int32_t time) const;
  /// bind() for many points at once, with the same result bit for bit:
  /// points index[0..count) of float arrays of `points` entries (positions
  /// xyz[3 i + 0..2], time stamps time[i]) into out[0..count). The search
  /// runs a lane's worth of points at a time in SIMD (Highway, runtime
  /// dispatch; plain bind() when INSTAMAP_SIMD=scalar). The loop closure's
  /// apply step binds the map's surfels with it.
  void bindMany(const float* xyz, const std::int32_t* time, std::size_t points, const std::uint32_t* index,
                std::size_t count, NodeBinding* out) const;
  /// The nodes [first, last) nearest in time to `time`, among which bind()
  /// chooses (temporal_candidates of them; a table per time stamp).
  std::pair<int, int> window(std::int32_t time) const;

  /// Optimises the nodes for the constraints (ElasticFusion Eq. 17), from
  /// the nodes' current deformation: `iterations` Levenberg-Marquardt
  /// iterations (0: the config's), starting at trust-region radius
  /// `initial_radius` (0: Ceres' default). A solve split into parts, each
  /// continuing at the last one's trust_region_radius, is the whole one up to
  /// Ceres' per-call set-up (its Jacobi scaling is computed anew).
  DeformationSolve optimise(const std::vector<DeformationConstraint>& constraints, int iterations = 0,
                            double initial_radius = 0.0);

  /// phi(p) for a point bound by `b`.
  Eigen::Vector3d deform(const Eigen::Vector3d& p, const NodeBinding& b) const;
  /// The deformed normal (unit length).
  Eigen::Vector3d deformNormal(const Eigen::Vector3d& n, const NodeBinding& b) const;
  /// A camera pose: its centre deformed as a point, its rotation by the
  /// nearest rotation to the weighted node rotations (ElasticFusion Eqs. 19-20).
  Pose deformPose(const Pose& camera_to_world, const NodeBinding& b) const;
  /// A surfel in single precision (the map's): its position as deform() and
  /// its normal as deformNormal(), in one pass over the nodes, from each
  /// node's deformation folded into an affine map (A p + c with A = R and
  /// c = g + t - R g) when the graph was optimised. The loop closure's apply
  /// step runs this on every surfel (BM_DeformationGraphApply).
  void deformSurfel(Eigen::Vector3f& position, Eigen::Vector3f& normal, const NodeBinding& b) const;

  const std::vector<Node>& nodes() const { return nodes_; }
  /// Graph edges (j, k) with j < k.
  const std::vector<std::pair<int, int>>& edges() const { return edges_; }
  const DeformationGraphConfig& config() const { return config_; }

private:
  DeformationGraphConfig config_;
  std::vector<Node> nodes_;  // ordered by time
  std::vector<std::pair<int, int>> edges_;
  // Per time stamp from first_time_: the first node of its window; every
  // window holds window_width_ nodes (window(), bind(), bindMany()).
  std::vector<std::int32_t> window_first_;
  int window_width_ = 0;
  std::int32_t first_time_ = 0;
  // Node positions as float arrays (bind()'s distances, contiguous per window).
  std::vector<float> gx_, gy_, gz_;
  // Per node, the deformation in single precision (deformSurfel()).
  struct AffineF {
    Eigen::Matrix3f A = Eigen::Matrix3f::Identity(), N = Eigen::Matrix3f::Identity();
    Eigen::Vector3f c = Eigen::Vector3f::Zero();
  };
  std::vector<AffineF> affine_;
  void updateAffine();
};

// ---- per-node maths (pure, templated for automatic derivatives) -----------

/// E_rot residuals of a 3x3 matrix stored row-major in x[0..8]: the column
/// products c1.c2, c1.c3, c2.c3 and c_i.c_i - 1 (Sumner Eq. 4).
template <typename T>
void rotationResiduals(const T* x, T* r) {
  const T c1[3] = {x[0], x[3], x[6]}, c2[3] = {x[1], x[4], x[7]}, c3[3] = {x[2], x[5], x[8]};
  auto dot = [](const T* a, const T* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  r[0] = dot(c1, c2);
  r[1] = dot(c1, c3);
  r[2] = dot(c2, c3);
  r[3] = dot(c1, c1) - T(1);
  r[4] = dot(c2, c2) - T(1);
  r[5] = dot(c3, c3) - T(1);
}

/// One node's deformation of a point: R (v - g) + g + t, with the node's
/// parameters x = [R row-major (9), t (3)].
template <typename T>
void nodeTransform(const T* x, const Eigen::Vector3d& g, const Eigen::Vector3d& v, T* out) {
  const T d[3] = {T(v.x() - g.x()), T(v.y() - g.y()), T(v.z() - g.z())};
  for (int r = 0; r < 3; ++r) out[r] = x[3 * r] * d[0] + x[3 * r + 1] * d[1] + x[3 * r + 2] * d[2] + T(g[r]) + x[9 + r];
}

/// Analytic Jacobian of nodeTransform with respect to the node's 12
/// parameters, 3x12 row-major: d out_a / d R_ac = (v - g)_c, d out_a / d t_a = 1.
void nodeTransformJacobian(const Eigen::Vector3d& g, const Eigen::Vector3d& v, double* J);
/// Analytic Jacobian of rotationResiduals, 6x12 row-major (zero for t).
void rotationJacobian(const double* x, double* J);

}  // namespace instamap::loop
