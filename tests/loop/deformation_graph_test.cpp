// Deformation graph (issue 12): binding by time and space, the optimisation
// meeting rigid constraints, pins holding, regularisation keeping the graph
// smooth, and the node maths' derivatives.
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include <ceres/jet.h>

#include "instamap/loop/deformation_graph.hpp"

namespace instamap::loop {
namespace {

/// Points along a 2 m line in x, times 0..n-1 in order.
void line(int n, std::vector<Eigen::Vector3d>& p, std::vector<std::int32_t>& t, double y = 0.0, int t0 = 0) {
  for (int i = 0; i < n; ++i) {
    p.emplace_back(2.0 * i / (n - 1), y + 0.05 * std::sin(i * 0.7), 0.02 * std::cos(i * 1.3));
    t.push_back(t0 + i);
  }
}

/// A graph over line(n): its points in `p`, their times in `t`.
DeformationGraph lineGraph(int n, std::vector<Eigen::Vector3d>& p, std::vector<std::int32_t>& t) {
  line(n, p, t);
  DeformationGraph g;
  g.build(p, t);
  return g;
}

Pose smallMotion() {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.03, -0.02, 0.01);
  return T;
}

TEST(DeformationGraph, BindingWeightsSumToOneAndSeparateTimes) {
  DeformationGraph g;
  std::vector<Eigen::Vector3d> p;
  std::vector<std::int32_t> t;
  line(40, p, t, 0.0, 0);
  line(40, p, t, 0.0, 1000);  // the same place mapped again much later
  g.build(p, t);
  ASSERT_EQ(g.nodes().size(), 80u);
  const Eigen::Vector3d q(1.0, 0.0, 0.0);
  const NodeBinding early = g.bind(q, 20), late = g.bind(q, 1020);
  ASSERT_EQ(early.count, 4);
  ASSERT_EQ(late.count, 4);
  double se = 0, sl = 0;
  for (int j = 0; j < 4; ++j) {
    se += early.weight[static_cast<std::size_t>(j)];
    sl += late.weight[static_cast<std::size_t>(j)];
    EXPECT_LT(g.nodes()[static_cast<std::size_t>(early.node[static_cast<std::size_t>(j)])].time, 1000);
    EXPECT_GE(g.nodes()[static_cast<std::size_t>(late.node[static_cast<std::size_t>(j)])].time, 1000);
  }
  EXPECT_NEAR(se, 1.0, 1e-6);
  EXPECT_NEAR(sl, 1.0, 1e-6);
  // The nearest node weighs most.
  EXPECT_GE(early.weight[0], early.weight[3]);
}

// bindMany() (the SIMD search the loop closure's apply step uses) gives
// bind()'s nodes and weights bit for bit: graphs smaller and larger than the
// window, every k, points outside the graph's times, nodes at the same place
// (ties), lane groups and their remainders, a point with a NaN coordinate.
TEST(DeformationGraph, BindManyMatchesBindBitForBit) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.5f, 1.5f);
  for (const int nodes : {1, 3, 7, 40, 300}) {
    for (const int k : {1, 2, 4, 8}) {
      for (const int candidates : {2, 5, 16, 40}) {
        DeformationGraphConfig cfg;
        cfg.neighbours = k;
        cfg.temporal_candidates = candidates;
        DeformationGraph g(cfg);
        std::vector<Eigen::Vector3d> p;
        std::vector<std::int32_t> t;
        for (int j = 0; j < nodes; ++j) {
          // Every third node repeats the one before: equal distances.
          p.push_back(j % 3 == 2 ? p.back() : Eigen::Vector3d(u(rng), u(rng), u(rng)));
          t.push_back(10 + 3 * j);
        }
        g.build(p, t);
        const int n = 61;  // not a whole number of lane groups
        std::vector<float> xyz;
        std::vector<std::int32_t> time;
        for (int i = 0; i < n; ++i) {
          // Some points exactly at nodes (a zero distance), some at random.
          const Eigen::Vector3f q = i % 5 == 0 ? p[static_cast<std::size_t>(i) % p.size()].cast<float>()
                                               : Eigen::Vector3f(u(rng), u(rng), u(rng));
          xyz.insert(xyz.end(), {q.x(), q.y(), q.z()});
          time.push_back(-20 + 7 * i);  // before, within and after the nodes' times
        }
        xyz[3 * 17 + 1] = std::numeric_limits<float>::quiet_NaN();
        std::vector<std::uint32_t> index;
        for (int i = n - 1; i >= 0; i -= 1 + i % 2) index.push_back(static_cast<std::uint32_t>(i));
        std::vector<NodeBinding> many(index.size());
        g.bindMany(xyz.data(), time.data(), static_cast<std::size_t>(n), index.data(), index.size(), many.data());
        for (std::size_t q = 0; q < index.size(); ++q) {
          const std::size_t i = index[q];
          const NodeBinding one =
              g.bind(Eigen::Vector3f(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]).cast<double>(), time[i]);
          SCOPED_TRACE("nodes " + std::to_string(nodes) + ", k " + std::to_string(k) + ", candidates " +
                       std::to_string(candidates) + ", point " + std::to_string(i));
          ASSERT_EQ(many[q].count, one.count);
          for (int j = 0; j < one.count; ++j) {
            const auto J = static_cast<std::size_t>(j);
            EXPECT_EQ(many[q].node[J], one.node[J]);
            EXPECT_EQ(std::memcmp(&many[q].weight[J], &one.weight[J], sizeof(float)), 0)
                << many[q].weight[J] << " against " << one.weight[J];
          }
        }
      }
    }
  }
}

TEST(DeformationGraph, NodeCountFollowsDensityAndCap) {
  DeformationGraphConfig c;
  c.surfels_per_node = 5000;
  c.max_nodes = 1000;
  const DeformationGraph g(c);
  EXPECT_EQ(g.nodeCount(0), 0u);
  EXPECT_EQ(g.nodeCount(100), 1u);
  EXPECT_EQ(g.nodeCount(500'000), 100u);
  EXPECT_EQ(g.nodeCount(50'000'000), 1000u);
}

TEST(DeformationGraph, RigidConstraintsAreMetExactly) {
  std::vector<Eigen::Vector3d> p;
  std::vector<std::int32_t> t;
  DeformationGraph g = lineGraph(30, p, t);
  const Pose M = smallMotion();
  std::vector<DeformationConstraint> cons;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d s(2.0 * i / 199.0, 0.03 * std::sin(i * 0.37), 0.03 * std::cos(i * 0.53));
    DeformationConstraint c;
    c.source = s;
    c.target = M * s;
    c.binding = g.bind(s, static_cast<std::int32_t>(i * 29 / 199));
    cons.push_back(c);
  }
  const DeformationSolve r = g.optimise(cons);
  ASSERT_TRUE(r.solved);
  EXPECT_GT(r.mean_error_before, 0.02);
  EXPECT_LT(r.mean_error_after, 1e-4);
  EXPECT_LT(r.max_error_after, 5e-4);
  // Points between the constraints follow the same motion, and so do poses.
  const Eigen::Vector3d q(1.234, 0.01, -0.01);
  const NodeBinding b = g.bind(q, 15);
  EXPECT_LT((g.deform(q, b) - M * q).norm(), 5e-4);
  Pose cam = Pose::Identity();
  cam.translation() = q;
  const Pose moved = g.deformPose(cam, b);
  EXPECT_LT((moved.translation() - (M * cam).translation()).norm(), 5e-4);
  EXPECT_LT(Eigen::AngleAxisd(moved.linear().transpose() * (M * cam).linear()).angle(), 1e-3);
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, -0.3, 1.0).normalized();
  EXPECT_LT((g.deformNormal(n, b) - M.linear() * n).norm(), 1e-3);
  // The single-precision surfel path (the apply step's) agrees with both.
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d s(0.04 * i, 0.02 * std::cos(i * 0.9), -0.02 * std::sin(i * 0.4));
    const NodeBinding bs = g.bind(s, static_cast<std::int32_t>(i * 29 / 49));
    Eigen::Vector3f pf = s.cast<float>(), nf = n.cast<float>();
    g.deformSurfel(pf, nf, bs);
    EXPECT_LT((pf.cast<double>() - g.deform(s, bs)).norm(), 1e-6) << i;
    EXPECT_LT((nf.cast<double>() - g.deformNormal(n, bs)).norm(), 1e-6) << i;
    EXPECT_NEAR(nf.norm(), 1.0f, 1e-6f);
  }
}

/// A chain whose first half is pinned and whose last node is pulled 10 cm.
struct PulledChain {
  DeformationGraph g;
  DeformationSolve r;
  Eigen::Vector3d pull{0.0, 0.10, 0.0};
  PulledChain() {
    std::vector<Eigen::Vector3d> p;
    std::vector<std::int32_t> t;
    line(60, p, t);
    g.build(p, t);
    std::vector<DeformationConstraint> cons;
    for (int i = 0; i < 20; ++i) {  // pins: source = target on the first third
      DeformationConstraint c;
      c.source = p[static_cast<std::size_t>(i)];
      c.target = c.source;
      c.binding = g.bind(c.source, t[static_cast<std::size_t>(i)]);
      cons.push_back(c);
    }
    DeformationConstraint c;
    c.source = p.back();
    c.target = p.back() + pull;
    c.binding = g.bind(c.source, t.back());
    cons.push_back(c);
    r = g.optimise(cons);
  }
};

TEST(DeformationGraph, PinnedNodesStayAndThePulledEndMoves) {
  const PulledChain c;
  ASSERT_TRUE(c.r.solved);
  const auto& nodes = c.g.nodes();
  // The pulled end reaches its target (the pins are far away along the chain).
  const Eigen::Vector3d end = c.g.deform(nodes.back().position, c.g.bind(nodes.back().position, nodes.back().time));
  EXPECT_LT((end - (nodes.back().position + c.pull)).norm(), 0.01);
  // Nodes among the pins do not move.
  for (std::size_t j = 2; j < 18; ++j) EXPECT_LT(nodes[j].t.norm(), 1e-3) << "node " << j;
}

TEST(DeformationGraph, RegularisationKeepsTheGraphSmooth) {
  const PulledChain c;
  ASSERT_TRUE(c.r.solved);
  const auto& nodes = c.g.nodes();
  // Displacement along the chain rises gradually from the pins to the pulled
  // end: no step between neighbours takes more than a fifth of the pull.
  double prev = 0.0;
  for (std::size_t j = 20; j < nodes.size(); ++j) {
    const Eigen::Vector3d d = c.g.deform(nodes[j].position, c.g.bind(nodes[j].position, nodes[j].time)) - nodes[j].position;
    const double along = d.dot(c.pull.normalized());
    EXPECT_LT(std::abs(along - prev), 0.2 * c.pull.norm()) << "node " << j;
    EXPECT_GT(along, prev - 2e-3) << "node " << j;  // monotone within 2 mm
    prev = along;
  }
}

TEST(DeformationGraph, ASolveSplitIntoPartsIsTheWholeSolve) {
  // The pulled chain's constraints, solved in one call of 4 iterations and
  // in two of 2, the second continuing at the first's trust-region radius.
  std::vector<Eigen::Vector3d> p;
  std::vector<std::int32_t> t;
  line(60, p, t);
  DeformationGraph whole, split;
  whole.build(p, t);
  split.build(p, t);
  std::vector<DeformationConstraint> cons;
  for (int i = 0; i < 60; ++i) {
    DeformationConstraint c;
    c.source = p[static_cast<std::size_t>(i)];
    c.target = i < 20 ? c.source : c.source + Eigen::Vector3d(0.0, 0.002 * (i - 19), 0.001 * (i - 19));
    c.binding = whole.bind(c.source, t[static_cast<std::size_t>(i)]);
    cons.push_back(c);
  }
  const DeformationSolve w = whole.optimise(cons, 4);
  const DeformationSolve a = split.optimise(cons, 2);
  ASSERT_TRUE(w.solved);
  ASSERT_TRUE(a.solved);
  ASSERT_FALSE(a.converged);
  EXPECT_EQ(a.iterations, 3);  // Ceres counts the start as iteration 0
  EXPECT_GT(a.trust_region_radius, 0.0);
  const DeformationSolve b = split.optimise(cons, 2, a.trust_region_radius);
  ASSERT_TRUE(b.solved);
  EXPECT_LT(b.mean_error_before, 0.1 * a.mean_error_before);  // it continued from the first part
  EXPECT_NEAR(b.mean_error_after, w.mean_error_after, 1e-5);
  for (std::size_t j = 0; j < whole.nodes().size(); ++j) {
    const auto& nw = whole.nodes()[j];
    const auto& ns = split.nodes()[j];
    EXPECT_LT((whole.deform(nw.position, whole.bind(nw.position, nw.time)) -
               split.deform(ns.position, split.bind(ns.position, ns.time))).norm(), 1e-4) << "node " << j;
  }
}

TEST(DeformationGraph, UnconstrainedGraphStaysAtIdentity) {
  std::vector<Eigen::Vector3d> p;
  std::vector<std::int32_t> t;
  DeformationGraph g = lineGraph(20, p, t);
  DeformationConstraint pin;
  pin.source = p[3];
  pin.target = p[3];
  pin.binding = g.bind(p[3], 3);
  const DeformationSolve r = g.optimise({pin});
  ASSERT_TRUE(r.solved);
  for (const auto& n : g.nodes()) {
    EXPECT_LT(n.t.norm(), 1e-6);  // metres: a micrometre
    EXPECT_LT((n.R - Eigen::Matrix3d::Identity()).norm(), 1e-6);
  }
}

TEST(DeformationGraph, AnalyticJacobiansMatchCeresAutodiffAndFiniteDifferences) {
  using J = ceres::Jet<double, 12>;
  double x[12] = {0.99, -0.05, 0.1, 0.04, 1.01, -0.02, -0.1, 0.03, 0.98, 0.01, -0.02, 0.03};
  const Eigen::Vector3d g(0.3, -0.2, 1.1), v(0.5, 0.1, 0.9);
  J xj[12];
  for (int i = 0; i < 12; ++i) xj[i] = J(x[i], i);
  J out[3], rot[6];
  nodeTransform(xj, g, v, out);
  rotationResiduals(xj, rot);
  // The analytic Jacobians the solver uses against Ceres' automatic ones.
  double Jt[36], Jr[72];
  nodeTransformJacobian(g, v, Jt);
  rotationJacobian(x, Jr);
  for (int i = 0; i < 12; ++i) {
    for (int r = 0; r < 3; ++r) EXPECT_NEAR(Jt[12 * r + i], out[r].v[i], 1e-12) << r << "," << i;
    for (int r = 0; r < 6; ++r) EXPECT_NEAR(Jr[12 * r + i], rot[r].v[i], 1e-12) << r << "," << i;
  }
  // And both against central differences.
  const double h = 1e-6;
  for (int i = 0; i < 12; ++i) {
    double xp[12], xm[12];
    std::copy(x, x + 12, xp);
    std::copy(x, x + 12, xm);
    xp[i] += h;
    xm[i] -= h;
    double op[3], om[3], rp[6], rm[6];
    nodeTransform(xp, g, v, op);
    nodeTransform(xm, g, v, om);
    rotationResiduals(xp, rp);
    rotationResiduals(xm, rm);
    for (int r = 0; r < 3; ++r) EXPECT_NEAR(out[r].v[i], (op[r] - om[r]) / (2 * h), 1e-6) << r << "," << i;
    for (int r = 0; r < 6; ++r) EXPECT_NEAR(rot[r].v[i], (rp[r] - rm[r]) / (2 * h), 1e-6) << r << "," << i;
  }
  // And the values: the identity is a rotation and moves nothing.
  const double id[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
  double o[3], r6[6];
  nodeTransform(id, g, v, o);
  rotationResiduals(id, r6);
  for (int r = 0; r < 3; ++r) EXPECT_DOUBLE_EQ(o[r], v[r]);
  for (double e : r6) EXPECT_DOUBLE_EQ(e, 0.0);
}

}  // namespace
}  // namespace instamap::loop
