#include <gtest/gtest.h>

#include <algorithm>

#include <omp.h>

#include <hwy/targets.h>

#include "instamap/map/splat_renderer.hpp"

using namespace instamap;
using namespace instamap::map;

namespace {

const Intrinsics kK{100, 100, 49.5, 39.5};

Surfel facing(float x, float y, float z, float r, int instance = 0) {
  Surfel s;
  s.position = {x, y, z};
  s.normal = {0, 0, -1};
  s.radius = r;
  s.confidence = 20.0f;
  s.colour = {200, 100, 50};
  s.instance = instance;
  s.p_object = instance != 0 ? 0.9f : 0.0f;  // labelled surfels are object surfels
  return s;
}

/// The pixel (row-major, 100x80 with kK) a centre q projects nearest to,
/// or -1 off the image: the point rule, written out for brute-force checks.
int centrePixel(const Eigen::Vector3f& q) {
  const float x = 100.0f * q.x() / q.z() + 49.5f, y = 100.0f * q.y() / q.z() + 39.5f;
  if (x < -0.5f || y < -0.5f) return -1;
  const int u = static_cast<int>(x + 0.5f), v = static_cast<int>(y + 0.5f);
  return u >= 100 || v >= 80 ? -1 : v * 100 + u;
}

/// n discs at random: centres uniform in [-x, x] x [-y, y] x [z0, z0 + dz],
/// radii in [r0, r0 + dr], normals tilted up to tilt / 2 per axis from facing
/// the camera (a fixed linear congruential sequence, so runs repeat). Every
/// `unstable_every`-th is unstable (0: none).
void addRandomDiscs(SurfelMap& m, std::uint32_t seed, int n, float x, float y, float z0, float dz, float r0, float dr,
                    float tilt, int unstable_every = 0) {
  std::uint32_t h = seed;
  auto next = [&h] {
    h = h * 1664525u + 1013904223u;
    return static_cast<float>(h >> 8) / static_cast<float>(1u << 24);
  };
  for (int i = 0; i < n; ++i) {
    Surfel s = facing(next() * 2.0f * x - x, next() * 2.0f * y - y, z0 + dz * next(), r0 + dr * next());
    s.normal = Eigen::Vector3f(tilt * (next() - 0.5f), tilt * (next() - 0.5f), -1.0f).normalized();
    const auto k = m.add(s);
    if (unstable_every > 0 && i % unstable_every == 0) m.confidence[static_cast<std::size_t>(k)] = 1.0f;
  }
}

}  // namespace

TEST(SplatRenderer, RayDiscDepth) {
  const Eigen::Vector3f c(0, 0, 2), n(0, 0, -1);
  EXPECT_FLOAT_EQ(rayDiscDepth(0.0f, 0.0f, c, n, 0.1f), 2.0f);
  EXPECT_LT(rayDiscDepth(0.1f, 0.0f, c, n, 0.1f), 0.0f);  // hits the plane 0.2 m from the centre
  EXPECT_LT(rayDiscDepth(0.0f, 0.0f, c, -n, 0.1f), 0.0f);  // back-facing
  const Eigen::Vector3f tilted = Eigen::Vector3f(0.5f, 0, -1).normalized();
  // Plane z = 2 + 0.5 x meets the ray t (0.02, 0, 1) at t = 2 / (1 - 0.5 * 0.02).
  EXPECT_NEAR(rayDiscDepth(0.02f, 0.0f, c, tilted, 0.5f), 2.0f / (1.0f - 0.5f * 0.02f), 1e-5f);
}

TEST(SplatRenderer, DiscCoversItsProjectedArea) {
  SurfelMap m;
  m.add(facing(0, 0, 2, 0.1f, 4));  // projects to a disc of radius 5 px
  SplatRenderer r(RenderConfig{}, kK, 100, 80);
  const RenderedModel out = r.render(m, Pose::Identity(), SurfelFilter::All, 0, true);
  const int covered = cv::countNonZero(out.index >= 0);
  EXPECT_NEAR(covered, M_PI * 25, 12);
  EXPECT_EQ(out.instance.at<int>(40, 50), 4);
  EXPECT_FLOAT_EQ(out.levels[0].depth.at<float>(40, 50), 2.0f);
  const cv::Vec3f v = out.levels[0].vertex.at<cv::Vec3f>(40, 50);
  EXPECT_NEAR(v[2], 2.0f, 1e-6f);
  EXPECT_EQ(out.colour.at<cv::Vec3b>(40, 50), cv::Vec3b(50, 100, 200));  // BGR
  EXPECT_EQ(out.levels[2].vertex.cols, 25);
}

TEST(SplatRenderer, ZBufferKeepsTheNearestAndRespectsFilters) {
  SurfelMap m;
  const auto far = m.add(facing(0, 0, 3, 0.3f));
  const auto near = m.add(facing(0, 0, 2, 0.05f));
  m.confidence[static_cast<std::size_t>(near)] = 1.0f;  // unstable
  SplatRenderer r(RenderConfig{}, kK, 100, 80);
  auto out = r.render(m, Pose::Identity(), SurfelFilter::Active, 0, false);
  EXPECT_EQ(out.index.at<int>(40, 50), near);
  out = r.render(m, Pose::Identity(), SurfelFilter::StableActive, 0, false);
  EXPECT_EQ(out.index.at<int>(40, 50), far);
  m.last_update[static_cast<std::size_t>(far)] = -500;  // inactive now
  out = r.render(m, Pose::Identity(), SurfelFilter::StableActive, 0, false);
  EXPECT_EQ(out.index.at<int>(40, 50), -1);
}

TEST(SplatRenderer, CullsWhatTheCameraCannotSee) {
  SurfelMap m;
  m.add(facing(0, 0, -2, 0.1f));   // behind the camera
  m.add(facing(50, 0, 2, 0.1f));   // far to the side
  SplatRenderer r(RenderConfig{}, kK, 100, 80);
  const auto out = r.render(m, Pose::Identity(), SurfelFilter::All, 0, false);
  EXPECT_EQ(cv::countNonZero(out.index >= 0), 0);
  EXPECT_EQ(out.surfels_considered, 0u);
}

TEST(SplatRenderer, PointIndexMapAndDeterminism) {
  SurfelMap m;
  for (int i = 0; i < 2000; ++i) m.add(facing(0.001f * static_cast<float>(i % 50) - 0.02f, 0.001f * static_cast<float>(i / 50) - 0.02f, 1.0f + 0.0001f * static_cast<float>(i), 0.002f));
  SplatRenderer r(RenderConfig{}, kK, 100, 80);
  const auto a = r.renderPoints(m, Pose::Identity(), SurfelFilter::All, 0);
  const auto b = r.renderPoints(m, Pose::Identity(), SurfelFilter::All, 0);
  EXPECT_EQ(cv::norm(a.index, b.index, cv::NORM_INF), 0.0);
  // Each occupied pixel holds the nearest surfel projecting there.
  const int i0 = a.index.at<int>(40, 50);
  ASSERT_GE(i0, 0);
  const Eigen::Vector2d uv = kK.project(m.position[static_cast<std::size_t>(i0)].cast<double>());
  EXPECT_EQ(std::lround(uv.x()), 50);
  EXPECT_EQ(std::lround(uv.y()), 40);
}

TEST(SplatRenderer, PointIndicesOfTwoFiltersEqualTwoPointRenders) {
  // Surfels of mixed age and confidence at mixed depths, several per pixel.
  SurfelMap m;
  for (int i = 0; i < 3000; ++i) {
    const auto k = m.add(facing(0.002f * static_cast<float>(i % 60) - 0.06f, 0.002f * static_cast<float>(i / 60) - 0.05f,
                                1.0f + 0.01f * static_cast<float>((i * 7) % 13), 0.002f));
    m.last_update[static_cast<std::size_t>(k)] = (i % 3 == 0) ? -1000 : 0;  // a third inactive
    if (i % 5 == 0) m.confidence[static_cast<std::size_t>(k)] = 1.0f;       // a fifth unstable
  }
  SplatRenderer r(RenderConfig{}, kK, 100, 80);
  const auto both = r.renderPointIndices(m, Pose::Identity(), SurfelFilter::Active, SurfelFilter::StableInactive, 0);
  const auto act = r.renderPoints(m, Pose::Identity(), SurfelFilter::Active, 0);
  const auto ina = r.renderPoints(m, Pose::Identity(), SurfelFilter::StableInactive, 0);
  EXPECT_EQ(cv::norm(both[0], act.index, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(both[1], ina.index, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::countNonZero(both[0] >= 0), 100);
  EXPECT_GT(cv::countNonZero(both[1] >= 0), 100);
  EXPECT_GT(cv::countNonZero(both[0] != both[1]), 100);  // the filters see different surfels
}

TEST(SplatRenderer, FrustumCullingKeepsOnlyCellsInView) {
  MapConfig c;
  c.cell_size = 0.2;
  SurfelMap m(c);
  m.add(facing(0, 0, 2, 0.01f));     // in view
  m.add(facing(0, 0, -2, 0.01f));    // behind
  m.add(facing(3, 0, 2, 0.01f));     // beside (half field of view ~27 degrees)
  m.add(facing(0, 0, 9, 0.01f));     // beyond the far plane (4 m)
  m.add(facing(0.5f, 0.3f, 1.5f, 0.01f));  // in view, off-centre
  SplatRenderer r(RenderConfig{}, kK, 100, 80);
  const auto out = r.render(m, Pose::Identity(), SurfelFilter::All, 0, false);
  EXPECT_EQ(out.surfels_considered, 2u);
  // Moving the camera brings the side surfel in and drops the others.
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(3, 0, 0);
  EXPECT_EQ(r.render(m, T, SurfelFilter::All, 0, false).surfels_considered, 1u);
}

TEST(SplatRenderer, AnyThreadCountGivesTheSameRenders) {
  // Each thread draws into its own depth buffer and the buffers are merged
  // by a per-pixel minimum: the result must not depend on how many threads
  // drew, nor on which surfels each drew. Many overlapping discs and points
  // at nearby depths, more than one work chunk per thread.
  SurfelMap m;
  addRandomDiscs(m, 12345, 30000, 0.8f, 0.6f, 1.5f, 0.5f, 0.004f, 0.01f, 0.3f, 4);  // a quarter unstable
  SplatRenderer r(RenderConfig{}, kK, 100, 80);
  const int threads_before = omp_get_max_threads();
  struct Renders {
    cv::Mat splat_index, splat_depth, point_index, point_depth;
    std::array<cv::Mat, 2> two;
  };
  auto renderWith = [&](int threads) {
    omp_set_num_threads(threads);
    Renders x;
    const RenderedModel s = r.render(m, Pose::Identity(), SurfelFilter::Stable, 0, true);
    x.splat_index = s.index.clone();
    x.splat_depth = s.levels[0].depth.clone();
    const RenderedModel p = r.renderPoints(m, Pose::Identity(), SurfelFilter::All, 0);
    x.point_index = p.index.clone();
    x.point_depth = p.levels[0].depth.clone();
    x.two = r.renderPointIndices(m, Pose::Identity(), SurfelFilter::All, SurfelFilter::Stable, 0);
    return x;
  };
  const Renders one = renderWith(1);
  ASSERT_GT(cv::countNonZero(one.splat_index >= 0), 4000);
  // Brute force for the point index map: the nearest centre per pixel, ties
  // to the smaller index.
  cv::Mat nearest(80, 100, CV_32S, cv::Scalar(-1));
  cv::Mat nearest_z(80, 100, CV_32F, cv::Scalar(0));
  for (std::size_t i = 0; i < m.slots(); ++i) {
    const Eigen::Vector3f& q = m.position[i];
    const int px = centrePixel(q);
    if (px < 0) continue;
    const int u = px % 100, v = px / 100;
    float& z = nearest_z.at<float>(v, u);
    if (nearest.at<int>(v, u) < 0 || q.z() < z) {
      z = q.z();
      nearest.at<int>(v, u) = static_cast<int>(i);
    }
  }
  EXPECT_EQ(cv::norm(one.point_index, nearest, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(one.two[0], nearest, cv::NORM_INF), 0.0);
  for (const int threads : {2, 3, 5, 12}) {  // 12: more than the 8 drawing threads a render uses
    const Renders x = renderWith(threads);
    EXPECT_EQ(cv::norm(x.splat_index, one.splat_index, cv::NORM_INF), 0.0) << threads << " threads";
    EXPECT_EQ(cv::norm(x.splat_depth, one.splat_depth, cv::NORM_INF), 0.0) << threads << " threads";
    EXPECT_EQ(cv::norm(x.point_index, one.point_index, cv::NORM_INF), 0.0) << threads << " threads";
    EXPECT_EQ(cv::norm(x.point_depth, one.point_depth, cv::NORM_INF), 0.0) << threads << " threads";
    EXPECT_EQ(cv::norm(x.two[0], one.two[0], cv::NORM_INF), 0.0) << threads << " threads";
    EXPECT_EQ(cv::norm(x.two[1], one.two[1], cv::NORM_INF), 0.0) << threads << " threads";
  }
  omp_set_num_threads(threads_before);
}

TEST(SplatRenderer, SimdPointProjectionMatchesTheReferenceOnEveryTarget) {
  // The point index maps project surfel centres in SIMD lanes: the same
  // pixels and depths as the scalar reference, bit for bit, on every target.
  // Centres inside and outside the image on every side, in front of the near
  // plane and behind the far one, tilted and back-facing, at a pose that is
  // not the identity, and a count that leaves a partial last block of lanes.
  SurfelMap m;
  addRandomDiscs(m, 7, 20011, 1.6f, 1.3f, 0.05f, 12.0f, 0.002f, 0.01f, 2.5f, 5);
  for (std::size_t i = 0; i < m.slots(); i += 7) m.normal[i] = -m.normal[i];  // back-facing
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(0.1, Eigen::Vector3d(0.3, -1.0, 0.2).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.05, -0.02, 0.1);
  // Centres that project onto the corners between pixels (exactly, in double
  // arithmetic): the float rounding of each operation decides their pixel,
  // so a kernel that sums in another order puts some of them elsewhere.
  for (int k = 0; k < 4000; ++k) {
    const double u = (k * 37) % 101 - 0.5, v = (k * 53) % 81 - 0.5, z = 0.5 + 0.0007 * k;
    const Eigen::Vector3d pc((u - kK.cx) / kK.fx * z, (v - kK.cy) / kK.fy * z, z);
    Surfel s = facing(0, 0, 1, 0.003f);
    s.position = (T * pc).cast<float>();
    s.normal = (T.linear() * Eigen::Vector3d(0, 0, -1)).cast<float>();
    m.add(s);
  }
  RenderConfig scalar_cfg;
  scalar_cfg.simd = false;
  const SplatRenderer scalar(scalar_cfg, kK, 100, 80);
  const RenderedModel ref = scalar.renderPoints(m, T, SurfelFilter::All, 0);
  const auto ref_two = scalar.renderPointIndices(m, T, SurfelFilter::All, SurfelFilter::Stable, 0);
  ASSERT_GT(cv::countNonZero(ref.index >= 0), 1500);
  ASSERT_GT(cv::countNonZero(ref.index < 0), 100);
  ASSERT_GT(cv::countNonZero(ref_two[0] != ref_two[1]), 100);  // the unstable fifth shows
  for (const std::int64_t target : hwy::SupportedAndGeneratedTargets()) {
    hwy::SetSupportedTargetsForTest(target);
    const SplatRenderer simd(RenderConfig{}, kK, 100, 80);
    const RenderedModel out = simd.renderPoints(m, T, SurfelFilter::All, 0);
    const auto two = simd.renderPointIndices(m, T, SurfelFilter::All, SurfelFilter::Stable, 0);
    EXPECT_EQ(cv::norm(out.index, ref.index, cv::NORM_INF), 0.0) << hwy::TargetName(target);
    EXPECT_EQ(cv::norm(out.levels[0].depth, ref.levels[0].depth, cv::NORM_INF), 0.0) << hwy::TargetName(target);
    EXPECT_EQ(cv::norm(two[0], ref_two[0], cv::NORM_INF), 0.0) << hwy::TargetName(target);
    EXPECT_EQ(cv::norm(two[1], ref_two[1], cv::NORM_INF), 0.0) << hwy::TargetName(target);
  }
  hwy::SetSupportedTargetsForTest(0);
}

TEST(SplatRenderer, SimdDiscsMatchTheReferenceOnEveryTarget) {
  // Discs of every size, tilt and position, some clipped by the image's
  // border or by the largest splat radius, some back-facing, some in front
  // of the near plane or beyond the far one, at a pose that is not the
  // identity: the SIMD projection of the discs and the SIMD rows must give
  // the scalar reference's keys bit for bit.
  SurfelMap m;
  addRandomDiscs(m, 99, 3000, 1.2f, 0.9f, 0.4f, 2.0f, 0.002f, 0.05f, 1.6f);
  addRandomDiscs(m, 5, 3001, 3.0f, 2.5f, 0.05f, 6.0f, 0.002f, 0.2f, 2.5f);
  for (std::size_t i = 3000; i < m.slots(); i += 5) m.normal[i] = -m.normal[i];  // back-facing
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(0.08, Eigen::Vector3d(-0.2, 1.0, 0.3).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(-0.03, 0.04, -0.05);
  RenderConfig scalar_cfg;
  scalar_cfg.simd = false;
  const RenderedModel ref = SplatRenderer(scalar_cfg, kK, 100, 80).render(m, T, SurfelFilter::All, 0, false);
  ASSERT_GT(cv::countNonZero(ref.index >= 0), 6000);
  for (const std::int64_t target : hwy::SupportedAndGeneratedTargets()) {
    hwy::SetSupportedTargetsForTest(target);
    const RenderedModel out = SplatRenderer(RenderConfig{}, kK, 100, 80).render(m, T, SurfelFilter::All, 0, false);
    int differ = 0;
    for (int v = 0; v < 80; ++v)
      for (int u = 0; u < 100; ++u) {
        const int a = out.index.at<int>(v, u), b = ref.index.at<int>(v, u);
        const float za = out.levels[0].depth.at<float>(v, u), zb = ref.levels[0].depth.at<float>(v, u);
        if ((a != b || za != zb) && differ++ < 3) {
          ADD_FAILURE() << hwy::TargetName(target) << " at " << u << "," << v << ": surfel " << a << " / " << b << ", depth " << za << " / " << zb;
        }
      }
    EXPECT_EQ(differ, 0) << hwy::TargetName(target);
  }
  hwy::SetSupportedTargetsForTest(0);
}

TEST(SplatRenderer, PointIndexMapReportsTheSurfelsItsPixelsHide) {
  // Random discs, many sharing a pixel: the hidden list is every drawn
  // surfel that is not its pixel's nearest, each once with its pixel, for
  // any thread count; with hidden_every 0 it stays empty.
  SurfelMap m;
  addRandomDiscs(m, 777, 20000, 0.8f, 0.6f, 1.5f, 0.5f, 0.004f, 0.01f, 0.3f);
  SplatRenderer r(RenderConfig{}, kK, 100, 80);
  EXPECT_TRUE(r.renderPoints(m, Pose::Identity(), SurfelFilter::All, 0).hidden.empty());
  // Brute force: each surfel's pixel by the point rule, and whether it is the one indexed there.
  const RenderedModel ref = r.renderPoints(m, Pose::Identity(), SurfelFilter::All, 0);
  std::vector<std::uint64_t> expected;
  for (std::size_t i = 0; i < m.slots(); ++i) {
    const int px = centrePixel(m.position[i]);
    if (px < 0 || ref.index.ptr<int>()[px] == static_cast<int>(i)) continue;
    expected.push_back(static_cast<std::uint64_t>(px) << 32 | i);
  }
  std::sort(expected.begin(), expected.end());
  ASSERT_GT(expected.size(), 5000u);  // the test has layers to find
  const int threads_before = omp_get_max_threads();
  for (const int threads : {1, 2, 5}) {
    omp_set_num_threads(threads);
    RenderedModel out = r.renderPoints(m, Pose::Identity(), SurfelFilter::All, 0, 1);
    EXPECT_EQ(cv::norm(out.index, ref.index, cv::NORM_INF), 0.0) << threads << " threads";
    std::sort(out.hidden.begin(), out.hidden.end());
    EXPECT_EQ(out.hidden, expected) << threads << " threads";
  }
  // Every third frame a third of the slots (slot % 3 == now % 3): over
  // three frames, each hidden surfel once.
  std::vector<std::uint64_t> shares;
  for (const int now : {6, 7, 8}) {
    const RenderedModel out = r.renderPoints(m, Pose::Identity(), SurfelFilter::All, now, 3);
    for (const std::uint64_t e : out.hidden) EXPECT_EQ((e & 0xFFFFFFFFu) % 3, static_cast<std::uint64_t>(now % 3));
    EXPECT_LT(out.hidden.size(), expected.size() / 2);
    shares.insert(shares.end(), out.hidden.begin(), out.hidden.end());
  }
  std::sort(shares.begin(), shares.end());
  EXPECT_EQ(shares, expected);
  omp_set_num_threads(threads_before);
  // The filter applies to the hidden ones too: none of the unstable set.
  SurfelMap u;
  for (int k = 0; k < 3; ++k) {
    Surfel s = facing(0.0f, 0.0f, 1.0f + 0.01f * static_cast<float>(k), 0.01f);
    s.confidence = k == 2 ? 1.0f : 20.0f;  // the farthest is unstable
    u.add(s);
  }
  const RenderedModel st = r.renderPoints(u, Pose::Identity(), SurfelFilter::Stable, 0, 1);
  ASSERT_EQ(st.hidden.size(), 1u);
  EXPECT_EQ(st.hidden[0] & 0xFFFFFFFFu, 1u);
  EXPECT_EQ(static_cast<int>(st.hidden[0] >> 32), 40 * 100 + 50);  // (0, 0, z) projects to (49.5, 39.5): pixel (50, 40)
}
