// The overview viewpoint and the rendered views of the map (map_rgb.png,
// map_instances.png), checked against the synthetic scene's ground truth.
#include <gtest/gtest.h>

#include <map>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "instamap/io/sequence.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "instamap/pipeline/mapper.hpp"
#include "instamap/report/map_views.hpp"
#include "instamap/synth/renderer.hpp"
#include "instamap/synth/scene.hpp"
#include "support/test_support.hpp"

namespace instamap {
namespace {

TEST(Overview, FramesEveryPointFromAbove) {
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 1000; ++i) {
    const float t = static_cast<float>(i) / 999.0f;
    pts.emplace_back(-1.0f + 2.5f * t, 0.3f * std::sin(20.0f * t), 2.0f + 1.5f * std::cos(7.0f * t));
  }
  // Cameras upright in a TUM-like world (y down), on one side of the points.
  std::vector<Pose> cams;
  for (int i = 0; i < 5; ++i) {
    Pose p = Pose::Identity();
    p.translation() = Eigen::Vector3d(0.2 * i, -0.1, 0.0);
    cams.push_back(p);
  }
  const Intrinsics K{525.0, 525.0, 319.5, 239.5};
  const report::OverviewConfig oc{40.0, 1.05, 0.0};
  const report::ViewPoint v = report::overviewViewPoint(pts, cams, K, 640, 480, oc);
  EXPECT_NEAR(v.up.dot(-Eigen::Vector3f::UnitY()), 1.0f, 1e-6f);
  // Above the target by the elevation angle, on the cameras' side (z < target's).
  const Eigen::Vector3f d = (v.eye - v.target).normalized();
  EXPECT_NEAR(std::asin(d.dot(v.up)) * 180.0f / 3.14159265f, 40.0f, 0.01f);
  EXPECT_LT(v.eye.z(), v.target.z());
  // A proper camera looking at the target; every point projects into the image.
  const Eigen::Matrix3d R = v.camera_to_world.linear();
  EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-9);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-9);
  const Eigen::Vector3d in_cam = v.camera_to_world.inverse() * v.target.cast<double>();
  EXPECT_NEAR(in_cam.x(), 0.0, 1e-5);
  EXPECT_NEAR(in_cam.y(), 0.0, 1e-5);
  EXPECT_GT(in_cam.z(), 0.0);
  EXPECT_GT(R.col(1).dot(-v.up.cast<double>()), 0.5);  // image down is world down
  for (const auto& p : pts) {
    const Eigen::Vector3d c = v.camera_to_world.inverse() * p.cast<double>();
    ASSERT_GT(c.z(), 0.0);
    const double u = K.fx * c.x() / c.z() + K.cx, w = K.fy * c.y() / c.z() + K.cy;
    EXPECT_TRUE(u >= 0 && u < 640 && w >= 0 && w < 480) << p.transpose();
  }
  EXPECT_EQ(report::overviewViewPoint({}, cams, K, 640, 480).eye, Eigen::Vector3f::Zero());
}

TEST(MapViews, MatchTheSceneAndTheReprojectedMasks) {
  test::SmallSemanticRun run;
  const int W = run.width, H = run.height;
  const auto& seq = run.seq;
  const auto& cams = run.cams;
  const pipeline::Mapper& mapper = run.mapper;
  const auto& tmp = run.tmp;
  std::vector<int> ids;
  for (const auto& s : semantics::summarizeInstances(mapper.map(), mapper.instances(), 3)) ids.push_back(s.id);
  ASSERT_GE(ids.size(), 3u);
  const semantics::OutputInstances shown(ids);
  std::map<std::uint32_t, int> id_of_colour;  // packed BGR -> instance id
  auto pack = [](const cv::Vec3b& c) { return (std::uint32_t{c[0]} << 16) | (std::uint32_t{c[1]} << 8) | c[2]; };
  for (int id : ids) {
    const auto c = semantics::instanceColourRgb8(id);
    id_of_colour[pack(cv::Vec3b(c[2], c[1], c[0]))] = id;
  }
  const auto grey = semantics::instanceColourRgb8(0);
  const std::uint32_t background = pack(cv::Vec3b(grey[2], grey[1], grey[0])), empty = pack(cv::Vec3b(255, 255, 255));
  const Intrinsics& K = seq.camera().K;

  // 1. At a frame's pose the instance picture is the reprojected mask in colour
  // (a frame from the middle: what the last frames saw first is not stable yet).
  const Pose& middle = cams[cams.size() / 2];
  const report::MapViews at_frame = report::renderMapViews(mapper.map(), shown, K, W, H, middle, mapper.frames());
  const cv::Mat mask = semantics::renderInstanceMask(mapper.renderer(), mapper.map(), middle, mapper.frames(), shown);
  int same = 0, covered = 0;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const std::uint32_t c = pack(at_frame.instances.at<cv::Vec3b>(v, u));
      const int id = c == empty || c == background ? 0 : id_of_colour.count(c) ? id_of_colour[c] : -1;
      covered += c != empty;
      same += id == mask.at<std::uint16_t>(v, u);
    }
  }
  EXPECT_GT(covered, W * H / 2);
  EXPECT_GE(same, W * H * 995 / 1000);

  // 2. From the overview pose, against the scene rendered from the same pose.
  std::vector<Eigen::Vector3f> pts;
  for (std::size_t i = 0; i < mapper.map().slots(); ++i)
    if (mapper.map().alive[i]) pts.push_back(mapper.map().position[i]);
  const report::ViewPoint vp = report::overviewViewPoint(pts, cams, K, W, H);
  const report::MapViews views = report::renderMapViews(mapper.map(), shown, K, W, H, vp.camera_to_world, mapper.frames());
  const Trajectory gt = io::readTrajectory(tmp / "seq" / "groundtruth.txt");
  // The map's frame is the first camera's, the scene's the ground truth's;
  // the middle frame's poses relate them (splitting the tracker's small drift).
  const std::size_t mid = cams.size() / 2;
  const Pose world_from_map = gt[mid].pose * cams[mid].inverse();
  synth::RenderConfig rc;
  rc.width = W;
  rc.height = H;
  rc.K = K;
  rc.noise = false;
  rc.optics_blur_sigma = 0.0;
  const synth::RenderedFrame truth = synth::render(synth::makeDefaultScene(), world_from_map * vp.camera_to_world, rc, 1);
  std::map<int, std::map<int, int>> votes;  // map instance (0 = background) -> scene label -> pixels
  cv::Mat instance_ids(H, W, CV_32S, cv::Scalar(-1));  // -1 where the map has no surfel
  double colour_error = 0.0;
  int map_pixels = 0;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const std::uint32_t c = pack(views.instances.at<cv::Vec3b>(v, u));
      if (c == empty) continue;
      ASSERT_TRUE(c == background || id_of_colour.count(c)) << "an unknown colour at " << u << "," << v;
      const int id = c == background ? 0 : id_of_colour[c];
      instance_ids.at<int>(v, u) = id;
      ++votes[id][truth.labels.at<std::uint16_t>(v, u)];
      const cv::Vec3b a = views.rgb.at<cv::Vec3b>(v, u), b = truth.rgb.at<cv::Vec3b>(v, u);
      colour_error += (std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2])) / 3.0;
      ++map_pixels;
    }
  }
  ASSERT_GT(map_pixels, W * H / 10);
  EXPECT_LT(colour_error / map_pixels, 20.0) << "the rgb picture is not the scene's colours";
  // Each instance lies on one object of the scene: allowing one pixel for the
  // tracker's drift, its pixels are that object's (precision: this checks the
  // picture's pose and projection) and cover most of the object where the map
  // has surface (recall: this is bounded by the map's segmentation, which the
  // simulated detector under-segments; eval iou measures that).
  int matched = 0;
  const cv::Mat k3 = cv::getStructuringElement(cv::MORPH_RECT, {3, 3});
  for (const auto& [id, by_label] : votes) {
    int total = 0, best = 0, best_label = 0;
    for (const auto& [l, n] : by_label) {
      total += n;
      if (n > best) best = n, best_label = l;
    }
    if (id == 0) {
      EXPECT_GT(by_label.count(0) ? by_label.at(0) : 0, 0.9 * total) << "background pixels on objects";
      continue;
    }
    if (total < 30) continue;  // hardly visible from above
    ASSERT_GT(best_label, 0) << "instance " << id << " drawn on the background";
    const cv::Mat object = truth.labels == best_label, mine = instance_ids == id, on_map = instance_ids >= 0;
    cv::Mat object_near, mine_near;
    cv::dilate(object, object_near, k3);
    cv::dilate(mine, mine_near, k3);
    const double precision = cv::countNonZero(mine & object_near) / static_cast<double>(cv::countNonZero(mine));
    const double recall = cv::countNonZero(object & on_map & mine_near) / static_cast<double>(cv::countNonZero(object & on_map));
    EXPECT_GT(precision, 0.9) << "instance " << id;
    EXPECT_GT(recall, 0.5) << "instance " << id;
    ++matched;
  }
  EXPECT_GE(matched, 3);
}

}  // namespace
}  // namespace instamap
