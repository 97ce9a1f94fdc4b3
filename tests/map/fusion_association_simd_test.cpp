// Fusion's association (pass 1) in SIMD lanes against its scalar reference,
// associatePixel, on every Highway target this build compiled and this CPU
// runs (util/simd.hpp): the same tests in the same order in float, so the
// matches must be identical, ties included.
#include <gtest/gtest.h>

#include <random>

#include <hwy/targets.h>

#include "instamap/map/surfel_fusion.hpp"

using namespace instamap;
using namespace instamap::map;

namespace {

/// Random planes that exercise every branch: missing depth and normals,
/// empty index-map pixels, surfels in front of and behind the window, normals
/// inside and outside the cone, stable and unstable surfels, and centres on a
/// quarter-pixel grid so that equal distances (ties) occur, and columns
/// without depth wider than any lane count. Width 643 leaves
/// a tail on every lane count.
struct Planes {
  int W = 643, H = 29;
  std::vector<float> depth, normal, model_depth, conf, model_normal, centre;
  std::vector<std::int32_t> index;
  AssociationPlanes view(const Eigen::Matrix3f& R) const {
    AssociationPlanes p;
    p.depth = depth.data();
    p.normal = normal.data();
    p.index = index.data();
    p.model_depth = model_depth.data();
    p.model_confidence = conf.data();
    p.model_normal = model_normal.data();
    p.centre = centre.data();
    p.width = W;
    p.height = H;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) p.R[3 * r + c] = R(r, c);
    p.stable_confidence = 10.0f;
    p.min_cos_normal = std::cos(30.0f * 3.14159265f / 180.0f);
    p.window = 0.01f;
    p.window_quadratic = 0.02f;
    return p;
  }
};

Planes makePlanes(const Eigen::Matrix3f& R, unsigned seed) {
  Planes P;
  const auto n = static_cast<std::size_t>(P.W * P.H);
  P.depth.resize(n);
  P.normal.resize(3 * n);
  P.model_depth.resize(n);
  P.conf.resize(n);
  P.model_normal.resize(3 * n);
  P.centre.resize(2 * n);
  P.index.resize(n);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> U(0.0f, 1.0f);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < n; ++i) {
    const int u = static_cast<int>(i % static_cast<std::size_t>(P.W)), v = static_cast<int>(i / static_cast<std::size_t>(P.W));
    const float z = 0.5f + 2.5f * U(rng);
    // A stretch without depth spans whole chunks of lanes.
    P.depth[i] = U(rng) < 0.08f || (u >= 100 && u < 160) ? 0.0f : z;
    const Eigen::Vector3f nc = Eigen::Vector3f(U(rng) - 0.5f, U(rng) - 0.5f, -1.0f).normalized();
    const bool no_normal = U(rng) < 0.05f;
    for (int k = 0; k < 3; ++k) P.normal[3 * i + static_cast<std::size_t>(k)] = no_normal ? nan : nc[k];
    P.index[i] = U(rng) < 0.2f ? -1 : static_cast<std::int32_t>(rng() % 100000);
    // Model depth about the measured one, some far in front or behind.
    P.model_depth[i] = z + 0.12f * (U(rng) - 0.5f) * (U(rng) < 0.3f ? 10.0f : 1.0f);
    P.conf[i] = U(rng) < 0.1f ? 10.0f : 20.0f * U(rng);  // some exactly at the threshold
    // World normal near the measured one's rotation, some far off.
    Eigen::Vector3f mw = R * nc + 0.6f * Eigen::Vector3f(U(rng) - 0.5f, U(rng) - 0.5f, U(rng) - 0.5f);
    if (U(rng) < 0.1f) mw = -mw;
    mw.normalize();
    for (int k = 0; k < 3; ++k) P.model_normal[3 * i + static_cast<std::size_t>(k)] = mw[k];
    P.centre[2 * i] = static_cast<float>(u) + 0.25f * static_cast<float>(static_cast<int>(rng() % 5) - 2);
    P.centre[2 * i + 1] = static_cast<float>(v) + 0.25f * static_cast<float>(static_cast<int>(rng() % 5) - 2);
  }
  return P;
}

}  // namespace

TEST(FusionAssociationSimd, MatchesTheReferenceOnEveryTarget) {
  const Eigen::Matrix3f R = Eigen::AngleAxisf(0.4f, Eigen::Vector3f(0.3f, -1.0f, 0.2f).normalized()).toRotationMatrix();
  const Planes P = makePlanes(R, 11);
  for (const bool free_space : {true, false}) {
    AssociationPlanes view = P.view(R);
    view.free_space_removal = free_space;
    const std::vector<PixelMatch> ref = associateImage(view, false);
    // The planes reach every outcome of the reference.
    int valid = 0, matched = 0, stable = 0, doomed = 0, differ = 0;
    for (const auto& m : ref) {
      valid += m.valid;
      matched += m.best >= 0;
      stable += m.best_stable >= 0;
      doomed += m.doomed >= 0;
      differ += m.best >= 0 && m.best_stable >= 0 && m.best != m.best_stable;
    }
    EXPECT_GT(valid, 1000);
    EXPECT_GT(matched, 1000);
    EXPECT_LT(matched, valid);
    EXPECT_GT(stable, 300);
    EXPECT_GT(differ, 100);
    EXPECT_EQ(doomed > 0, free_space);
    for (const std::int64_t target : hwy::SupportedAndGeneratedTargets()) {
      hwy::SetSupportedTargetsForTest(target);
      const std::vector<PixelMatch> out = associateImage(view, true);
      int wrong = 0;
      for (std::size_t i = 0; i < ref.size(); ++i) {
        const PixelMatch &a = out[i], &b = ref[i];
        // Invalid pixels too: no match at all.
        const bool same = a.valid == b.valid && a.best == b.best && a.best_px == b.best_px &&
                          a.best_stable == b.best_stable && a.best_stable_px == b.best_stable_px &&
                          a.doomed == b.doomed && a.best_d2 == b.best_d2 && a.best_stable_d2 == b.best_stable_d2;
        if (!same && wrong++ < 3) {
          ADD_FAILURE() << hwy::TargetName(target) << " differs at pixel " << i % static_cast<std::size_t>(P.W) << ","
                        << i / static_cast<std::size_t>(P.W) << ": best " << a.best << " / " << b.best << ", stable "
                        << a.best_stable << " / " << b.best_stable << ", doomed " << a.doomed << " / " << b.doomed;
        }
      }
      EXPECT_EQ(wrong, 0) << hwy::TargetName(target);
    }
    hwy::SetSupportedTargetsForTest(0);
  }
}
