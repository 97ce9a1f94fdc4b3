#pragma once
/// Pictures of a finished map from the map's own splat renderer: an overview
/// viewpoint that frames the whole map, and the map rendered from it in its
/// colours (map_rgb.png) and in its instances' colours (map_instances.png).
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "instamap/core/camera.hpp"
#include "instamap/core/pose.hpp"
#include "instamap/map/surfel_map.hpp"
#include "instamap/semantics/instance_export.hpp"

namespace instamap::report {

struct OverviewConfig {
  double elevation_deg = 40.0;  ///< angle of the view above the horizontal plane, (0, 90)
  double margin = 1.05;         ///< distance factor beyond the tight fit, >= 1
  double trim = 0.01;           ///< fraction of points ignored at each end of each axis (outliers), [0, 0.2]
};

struct ViewPoint {
  Eigen::Vector3f eye = Eigen::Vector3f::Zero(), target = Eigen::Vector3f::Zero(), up = -Eigen::Vector3f::UnitY();
  Eigen::Vector3f box_min = Eigen::Vector3f::Zero(), box_max = Eigen::Vector3f::Zero();  ///< the trimmed box framed
  Pose camera_to_world = Pose::Identity();  ///< camera frame x right, y down, z forward
};

/// Up in the world: the cameras' mean "up" (minus their y axis; a hand-held or
/// robot camera is mostly upright); -y when there are no cameras.
Eigen::Vector3f worldUp(const std::vector<Pose>& cameras);

/// Camera-to-world pose at `eye` looking at `target` with `up` roughly up in
/// the image. `up` must not be parallel to the view direction.
Pose lookAt(const Eigen::Vector3f& eye, const Eigen::Vector3f& target, const Eigen::Vector3f& up);

/// An overview of `points` (the map) for a camera with intrinsics K and size
/// width x height: looking at the centre of the points' trimmed bounding box
/// from above (elevation_deg) and from the side the cameras were on, far
/// enough for the box's bounding sphere to fit the narrower field of view.
/// Empty points give an identity view.
ViewPoint overviewViewPoint(const std::vector<Eigen::Vector3f>& points, const std::vector<Pose>& cameras,
                            const Intrinsics& K, int width, int height, const OverviewConfig& config = {});

struct MapViews {
  cv::Mat rgb;        ///< CV_8UC3 BGR, the surfels' colours, white where no surfel
  cv::Mat instances;  ///< CV_8UC3 BGR, semantics::instanceColour of the output instance (grey: background)
};

/// Renders every stable surfel of `map` from `pose` (no culling distance
/// beyond what the pose needs): the confirmed map, as the masks show it.
MapViews renderMapViews(const map::SurfelMap& map, const semantics::OutputInstances& shown, const Intrinsics& K,
                        int width, int height, const Pose& camera_to_world, int now);

}  // namespace instamap::report
