// Issue 10: mask outlines moved to depth edges and creases.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "instamap/io/sequence.hpp"
#include "instamap/preprocess/frame_preprocessor.hpp"
#include "instamap/semantics/geometric_outline.hpp"
#include "instamap/semantics/segmenter.hpp"
#include "support/test_support.hpp"

using namespace instamap::semantics;

namespace {

cv::Mat filled(cv::Size s, cv::Vec3f n) { return cv::Mat(s, CV_32FC3, cv::Scalar(n[0], n[1], n[2])); }

/// A fronto-parallel scene: points at depth z per pixel (pixel pitch 1 mm).
cv::Mat points(const cv::Mat& depth) {
  cv::Mat x(depth.size(), CV_32FC3);
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) x.at<cv::Vec3f>(v, u) = {0.001f * u, 0.001f * v, depth.at<float>(v, u)};
  return x;
}

/// The scene of the tests: a wall at 1.3 m, an object 20x20 px at 1 m, and
/// below it a table (normals up) at the object's depth.
struct Scene {
  cv::Size size{60, 40};
  cv::Mat depth, normal;
  cv::Rect object{20, 10, 20, 20};
  Scene() {
    depth = cv::Mat(size, CV_32F, cv::Scalar(1.3f));
    normal = filled(size, {0, 0, -1});
    depth(object).setTo(1.0f);
    depth(cv::Rect(10, 30, 40, 10)).setTo(1.0f);
    normal(cv::Rect(10, 30, 40, 10)).setTo(cv::Scalar(0, -1, 0));
  }
};

GeometricOutlineConfig on(int grow) {
  GeometricOutlineConfig c;
  c.enabled = true;
  c.grow_px = grow;
  return c;
}

}  // namespace

TEST(GeometricOutline, SameSurfaceRule) {
  const cv::Vec3f front(0, 0, -1), up(0, -1, 0), x(0, 0, 1);
  EXPECT_TRUE(sameSurface(x, front, {0.001f, 0, 1.005f}, front, 0.01f, 0.82f, false));
  EXPECT_FALSE(sameSurface(x, front, {0.001f, 0, 1.3f}, front, 0.01f, 0.82f, false)) << "depth jump";
  EXPECT_FALSE(sameSurface(x, front, {0, 0.001f, 1}, up, 0.01f, 0.82f, false)) << "crease";
  EXPECT_FALSE(sameSurface({0, 0, 0}, front, x, front, 0.01f, 0.82f, false)) << "invalid point";
  EXPECT_FALSE(sameSurface(x, {NAN, 0, 0}, x, front, 0.01f, 0.82f, false)) << "invalid normal";
  EXPECT_TRUE(sameSurface({0, 0, 3}, front, {0.001f, 0, 3.05f}, front, 0.01f, 0.82f, false))
      << "the window grows with z^2";
  // A box's top edge seen from the front and above: from the top face (normal
  // towards the camera and up) down onto the front face, normals diverge.
  const cv::Vec3f top = cv::normalize(cv::Vec3f(0, -1, -1)), face(0, 0, -1);
  const cv::Vec3f on_top(0, -0.001f, 1.001f), on_face(0, 0.001f, 1.0f);
  EXPECT_FALSE(sameSurface(on_top, top, on_face, face, 0.01f, 0.9f, false));
  EXPECT_TRUE(sameSurface(on_top, top, on_face, face, 0.01f, 0.9f, true)) << "convex passes";
  // A cup on a table: from its front face down onto the table, which comes towards the camera: concave.
  const cv::Vec3f table = cv::normalize(cv::Vec3f(0, -1, -0.3f));
  EXPECT_FALSE(sameSurface(on_face, face, {0, 0.002f, 0.995f}, table, 0.01f, 0.9f, true)) << "concave stops";
  // A convex bend passes only as an edge: not when the far point drops off the near one's tangent plane.
  const cv::Vec3f turned = cv::normalize(cv::Vec3f(0.8f, 0, -0.6f));
  EXPECT_FALSE(isCrease(x, front, {0.001f, 0, 1.0f}, turned, 0.9f, true, 0.01f));
  EXPECT_TRUE(isCrease(x, front, {0.001f, 0, 1.05f}, turned, 0.9f, true, 0.01f));
  EXPECT_TRUE(isCrease(x, front, {0.001f, 0, 1.0f}, turned, 0.9f, false, 0.01f));
}

TEST(GeometricOutline, ABleedingMaskIsCutAtTheSilhouetteAndTheCrease) {
  const Scene s;
  cv::Mat mask = cv::Mat::zeros(s.size, CV_8UC1);
  mask(cv::Rect(17, 7, 26, 26)).setTo(230);  // bleeds 3 px all round, onto the wall and the table
  const cv::Mat out = geometricOutline(mask, 0.5, points(s.depth), s.normal, on(0));
  EXPECT_EQ(cv::countNonZero(out), 20 * 20) << "exactly the object";
  EXPECT_EQ(cv::countNonZero(out(s.object)), 400);
  // Without geometry to stop it, the whole mask is kept.
  const cv::Mat flat(s.size, CV_32F, cv::Scalar(1.0f));
  EXPECT_EQ(cv::countNonZero(geometricOutline(mask, 0.5, points(flat), filled(s.size, {0, 0, -1}), on(0))), 26 * 26);
  // Off, it is the mask as detected.
  GeometricOutlineConfig off;
  off.enabled = false;
  EXPECT_EQ(cv::countNonZero(geometricOutline(mask, 0.5, points(s.depth), s.normal, off)), 26 * 26);
}

TEST(GeometricOutline, AnUnderSegmentedMaskGrowsToTheObjectsOutlineAndNoFurther) {
  const Scene s;
  cv::Mat mask = cv::Mat::zeros(s.size, CV_8UC1);
  mask(cv::Rect(21, 11, 18, 18)).setTo(100);  // soft, below 0.5, in the first pixel out
  mask(cv::Rect(22, 12, 16, 16)).setTo(200);  // a 2 px rim missed all round
  const cv::Mat out = geometricOutline(mask, 0.5, points(s.depth), s.normal, on(3));
  cv::Mat binary = out > 127;
  EXPECT_EQ(cv::countNonZero(binary), 20 * 20) << "the rim is pulled in, the wall and the table are not";
  EXPECT_EQ(cv::countNonZero(binary(s.object)), 400);
  EXPECT_EQ(out.at<std::uint8_t>(10, 20), 200) << "reached pixels take the core's probability";
  // It reaches at most grow_px beyond the mask (a disc: the corners are further).
  const int one = cv::countNonZero(geometricOutline(mask, 0.5, points(s.depth), s.normal, on(1)) > 127);
  EXPECT_LE(one, 18 * 18);
  EXPECT_GE(one, 18 * 18 - 4);
  // An empty mask stays empty.
  const cv::Mat none = cv::Mat::zeros(s.size, CV_8UC1);
  EXPECT_EQ(cv::countNonZero(geometricOutline(none, 0.5, points(s.depth), s.normal, on(3))), 0);
}

TEST(GeometricOutline, AGrazingSurfaceIsContinuousAndASilhouetteIsNot) {
  // A plane seen at 80 degrees: 1 mm across, 5.7 mm deeper per pixel, more
  // than half the window, yet on the plane.
  const cv::Vec3f n = cv::normalize(cv::Vec3f(-0.985f, 0, -0.174f));
  const cv::Vec3f x1(0, 0, 1), x2(0.001f, 0, 1.0057f);
  EXPECT_TRUE(sameSurface(x1, n, x2, n, 0.005f, 0.82f, false));
  // The wall 5.7 mm behind that grazing point, facing the camera: off its tangent plane.
  EXPECT_FALSE(sameSurface(x1, n, x2, {0, 0, -1}, 0.005f, 0.82f, false));
}

TEST(GeometricOutline, OneGapInTheBoundaryLetsTheOutlineThroughThereOnly) {
  // The object, a ring of pixels without geometry round it except a gap of
  // two pixels below, and all round beyond it a surface continuous with the
  // object's (front-facing, same depth): growth may pass the gap, but must
  // not then spread round the object.
  const cv::Size size(60, 50);
  cv::Mat depth(size, CV_32F, cv::Scalar(1.0f));
  cv::Mat normal = filled(size, {0, 0, -1});
  const cv::Rect object(20, 10, 20, 20), ring(19, 9, 22, 22);
  cv::rectangle(depth, ring, cv::Scalar(0.0f), 1);
  depth(cv::Rect(29, 30, 2, 1)).setTo(1.0f);  // the gap
  cv::Mat mask = cv::Mat::zeros(size, CV_8UC1);
  mask(object).setTo(200);
  const cv::Mat out = geometricOutline(mask, 0.5, points(depth), normal, on(6)) > 127;
  EXPECT_EQ(cv::countNonZero(out(object)), 400);
  EXPECT_EQ(cv::countNonZero(out(cv::Rect(0, 0, 60, 9))), 0) << "nothing above the object";
  EXPECT_EQ(cv::countNonZero(out(cv::Rect(0, 0, 19, 50))), 0) << "nothing left of it";
  EXPECT_EQ(cv::countNonZero(out(cv::Rect(41, 0, 19, 50))), 0) << "nothing right of it";
  const int below = cv::countNonZero(out(cv::Rect(0, 30, 60, 20)));
  EXPECT_GT(below, 0) << "through the gap";
  EXPECT_LE(below, 2 * 6) << "straight out of the gap, no further than grow_px";
}

TEST(GeometricOutline, MaskPixelsWithoutGeometryKeepTheirDetection) {
  const Scene s;
  cv::Mat depth = s.depth.clone();
  depth(cv::Rect(20, 10, 20, 2)).setTo(0.0f);  // the object's top two rows unmeasured
  cv::Mat mask = cv::Mat::zeros(s.size, CV_8UC1);
  mask(s.object).setTo(200);
  const cv::Mat out = geometricOutline(mask, 0.5, points(depth), s.normal, on(3));
  EXPECT_EQ(cv::countNonZero(out(cv::Rect(20, 10, 20, 2)) == 200), 40) << "no evidence against them";
  EXPECT_EQ(cv::countNonZero(out > 127), 400);
}

TEST(GeometricOutline, ASmoothedCreaseStopsGrowthWhereItsTurnAddsUp) {
  // Normals that turn from facing the camera to facing up over 6 pixel rows,
  // 15 degrees each (less than the crease angle per pixel), on a concave
  // bend: the outline must not follow the turn all the way round.
  const cv::Size size(40, 40);
  cv::Mat depth(size, CV_32F, cv::Scalar(1.0f));
  cv::Mat normal = filled(size, {0, 0, -1});
  cv::Mat x = points(depth);
  for (int v = 20; v < 40; ++v) {
    const float a = static_cast<float>(std::min(6, v - 19)) * 15.0f * 3.14159265f / 180.0f;
    for (int u = 0; u < 40; ++u) {
      normal.at<cv::Vec3f>(v, u) = {0, -std::sin(a), -std::cos(a)};
      x.at<cv::Vec3f>(v, u)[2] = 1.0f - 0.001f * static_cast<float>(v - 19);  // comes towards the camera: concave
    }
  }
  cv::Mat mask = cv::Mat::zeros(size, CV_8UC1);
  mask(cv::Rect(10, 5, 20, 13)).setTo(200);  // ends 2 px before the bend
  GeometricOutlineConfig c = on(12);
  const cv::Mat out = geometricOutline(mask, 0.5, x, normal, c) > 127;
  EXPECT_GT(cv::countNonZero(out.row(19)), 0) << "the flat part up to the bend is pulled in";
  EXPECT_EQ(cv::countNonZero(out(cv::Rect(0, 24, 40, 16))), 0) << "the far side of the bend is not";
  c.crease_reach_px = 1;  // comparing neighbours only, each 15 degree step passes
  EXPECT_GT(cv::countNonZero((geometricOutline(mask, 0.5, x, normal, c) > 127)(cv::Rect(0, 24, 40, 16))), 0);
}

TEST(GeometricOutline, SurfaceGeometryTakesSurfelsOnTheSurfaceAndTheFrameElsewhere) {
  instamap::map::SurfelMap map;
  instamap::map::Surfel on_surface, behind;
  on_surface.position = {0.0f, 0.0f, 1.002f};
  on_surface.normal = {0.0f, 0.0f, 1.0f};  // facing away: flipped to face the camera
  behind.position = {0.0f, 0.0f, 1.5f};
  map.add(on_surface);
  map.add(behind);
  instamap::map::RenderedModel index;
  index.index = cv::Mat(1, 3, CV_32S, cv::Scalar(-1));
  index.index.at<int>(0, 0) = 0;
  index.index.at<int>(0, 1) = 1;
  const cv::Mat frame_x(1, 3, CV_32FC3, cv::Scalar(0, 0, 1.0f));
  const cv::Mat frame_n = filled({3, 1}, cv::normalize(cv::Vec3f(0, -0.1f, -1)));
  SurfaceImage surface;
  surfaceGeometry(map, index, instamap::Pose::Identity(), frame_x, frame_n, 0.01f, cv::Rect(0, 0, 3, 1), surface);
  const cv::Mat& x = surface.vertex;
  const cv::Mat& n = surface.normal;
  EXPECT_FLOAT_EQ(x.at<cv::Vec3f>(0, 0)[2], 1.002f) << "the surfel";
  EXPECT_FLOAT_EQ(n.at<cv::Vec3f>(0, 0)[2], -1.0f) << "facing the camera";
  EXPECT_FLOAT_EQ(x.at<cv::Vec3f>(0, 1)[2], 1.0f) << "a surfel behind the measured surface is not it";
  EXPECT_FLOAT_EQ(n.at<cv::Vec3f>(0, 1)[1], frame_n.at<cv::Vec3f>(0, 1)[1]);
  EXPECT_FLOAT_EQ(x.at<cv::Vec3f>(0, 2)[2], 1.0f) << "no surfel: the frame";
  // Next frame, another region: outside it, nothing is valid any more.
  surfaceGeometry(map, index, instamap::Pose::Identity(), frame_x, frame_n, 0.01f, cv::Rect(2, 0, 1, 1), surface);
  EXPECT_EQ(surface.vertex.at<cv::Vec3f>(0, 0)[2], 0.0f);
  EXPECT_EQ(surface.vertex.at<cv::Vec3f>(0, 1)[2], 0.0f);
  EXPECT_FLOAT_EQ(surface.vertex.at<cv::Vec3f>(0, 2)[2], 1.0f);
}

TEST(GeometricOutline, SteepStepRule) {
  const float tan80 = std::tan(80.0f * 3.14159265f / 180.0f);
  // A plane seen at 80 degrees (1 mm across, 5.7 mm deeper): not steep.
  EXPECT_FALSE(steepStep({0, 0, 1}, {0.001f, 0, 1.0057f}, tan80, 0.005f));
  // A jump of 30 cm behind a silhouette, 1 mm across: steep.
  EXPECT_TRUE(steepStep({0, 0, 1}, {0.001f, 0, 1.3f}, tan80, 0.005f));
  // Within the noise window it is not, however small the step across.
  EXPECT_FALSE(steepStep({0, 0, 1}, {0, 0, 1.004f}, tan80, 0.005f));
  // Off the optical axis the line of sight is the points' own ray, not z.
  const cv::Vec3f far_off(0.5f, 0, 1), along_ray = far_off * 1.3f;
  EXPECT_TRUE(steepStep(far_off, along_ray + cv::Vec3f(0, 0.001f, 0), tan80, 0.005f));
  EXPECT_FALSE(steepStep(far_off, far_off + cv::Vec3f(0.001f, 0, 0.005f), tan80, 0.005f))
      << "a step mostly across the ray there";
  // Normals estimated across the jump lie nearly along it on both sides: the
  // tangent planes alone take the jump for a surface, the steep test does not.
  const cv::Vec3f mixed = cv::normalize(cv::Vec3f(-1, 0, -0.003f));
  const cv::Vec3f x1(0, 0, 1), x2(-0.001f, 0, 1.3f);
  EXPECT_TRUE(depthContinuous(x1, mixed, x2, mixed, 0.01f));
  EXPECT_FALSE(depthContinuous(x1, mixed, x2, mixed, 0.01f, tan80));
  EXPECT_TRUE(depthContinuous(x1, {0, 0, -1}, {0.001f, 0, 1.005f}, {0, 0, -1}, 0.01f, tan80)) << "a plain surface";
}

// Frame 0 of the built-in scene (320x240, Kinect noise) with its simulated
// (under-segmenting) detections, outlined with convex edges passing beyond
// the masks: no outline may cross its object's silhouette onto what lies
// behind it.
TEST(GeometricOutline, OnTheBuiltInSceneNoOutlineCrossesASilhouette) {
  instamap::test::TempDir tmp;
  instamap::test::makeSmallSequence(tmp / "seq", 1, 320, 240);
  const auto seq = instamap::io::Sequence::open(tmp / "seq");
  const auto f = seq.load(0);
  const instamap::preprocess::FramePreprocessor pre({}, seq.camera().K, seq.camera().depth_units_per_metre);
  const auto pyr = pre.process(f.rgb, f.depth);
  const cv::Mat& vertex = pyr.levels[0].vertex;
  cv::Mat labels = cv::imread((tmp / "seq" / "labels" / (f.info.stem + ".png")).string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(labels.empty());
  labels.convertTo(labels, CV_32S);
  PredictionsSegmenter seg(tmp / "seq" / "predictions", true);
  const auto det = seg.segment({0, f.info.stem, f.rgb.size(), &f.rgb});
  ASSERT_TRUE(det && det->instances.size() >= 3);
  struct Strays {
    int off = 0;     // outline pixels more than 2 px from the object
    int behind = 0;  // of them, more than 5 cm in depth from every object pixel within 5 px (across a silhouette)
  };
  auto strays = [&](double incidence_deg, bool convex) {
    GeometricOutlineConfig c;
    c.convex_passes = convex;
    c.edge_incidence_deg = incidence_deg;
    Strays s;
    for (const auto& d : det->instances) {
      // The object is the ground-truth label most of the detection covers.
      const cv::Mat binary = d.mask > 127;
      std::map<int, int> votes;
      for (int v = 0; v < binary.rows; ++v)
        for (int u = 0; u < binary.cols; ++u)
          if (binary.at<std::uint8_t>(v, u) && labels.at<int>(v, u) > 0) ++votes[labels.at<int>(v, u)];
      if (votes.empty()) continue;
      const int object =
          std::max_element(votes.begin(), votes.end(), [](const auto& a, const auto& b) { return a.second < b.second; })
              ->first;
      cv::Mat distance;
      cv::distanceTransform(labels != object, distance, cv::DIST_L2, cv::DIST_MASK_5);
      const cv::Mat out = geometricOutline(d.mask, 0.5, vertex, pyr.levels[0].normal, c) > 127;
      for (int v = 0; v < out.rows; ++v)
        for (int u = 0; u < out.cols; ++u) {
          if (!out.at<std::uint8_t>(v, u) || !(distance.at<float>(v, u) > 2.0f)) continue;
          ++s.off;
          const float z = vertex.at<cv::Vec3f>(v, u)[2];
          float closest = std::numeric_limits<float>::infinity();
          for (int b = std::max(0, v - 5); b <= std::min(out.rows - 1, v + 5); ++b)
            for (int a = std::max(0, u - 5); a <= std::min(out.cols - 1, u + 5); ++a)
              if (labels.at<int>(b, a) == object && vertex.at<cv::Vec3f>(b, a)[2] > 0.0f)
                closest = std::min(closest, std::abs(vertex.at<cv::Vec3f>(b, a)[2] - z));
          s.behind += closest > 0.05f;
        }
    }
    return s;
  };
  const Strays convex = strays(80.0, true), convex_tangent_only = strays(90.0, true);
  EXPECT_EQ(convex.behind, 0) << convex.off << " pixels more than 2 px off the object";
  EXPECT_GT(convex_tangent_only.behind, 0) << "without the steep test the scene's silhouettes leak (what this guards)";
  const Strays plain = strays(80.0, false), plain_tangent_only = strays(90.0, false);
  EXPECT_EQ(plain.behind, 0);
  EXPECT_LT(plain.off, plain_tangent_only.off) << "the steep test also keeps the default outline closer to its object";
}
