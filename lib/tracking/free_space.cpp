#include "instamap/tracking/free_space.hpp"

#include <cmath>

namespace instamap::tracking {

FreeSpaceCount countBehindModel(const preprocess::Level& live, const map::ModelLevel& model, const Pose& model_pose,
                                const Pose& camera_to_world, float margin) {
  // Live camera -> model camera, in float like the rendered planes.
  const Eigen::Matrix4f M = (model_pose.inverse() * camera_to_world).matrix().cast<float>();
  const int W = live.vertex.cols, H = live.vertex.rows;
  const int MW = model.depth.cols, MH = model.depth.rows;
  const auto fx = static_cast<float>(live.K.fx), fy = static_cast<float>(live.K.fy);
  const auto cx = static_cast<float>(live.K.cx), cy = static_cast<float>(live.K.cy);
  std::size_t compared = 0, behind = 0;
#pragma omp parallel for reduction(+ : compared, behind) schedule(static)
  for (int v = 0; v < H; ++v) {
    const auto* row = live.vertex.ptr<cv::Vec3f>(v);
    for (int u = 0; u < W; ++u) {
      const cv::Vec3f& p = row[u];
      if (std::isnan(p[0])) continue;
      const float x = M(0, 0) * p[0] + M(0, 1) * p[1] + M(0, 2) * p[2] + M(0, 3);
      const float y = M(1, 0) * p[0] + M(1, 1) * p[1] + M(1, 2) * p[2] + M(1, 3);
      const float z = M(2, 0) * p[0] + M(2, 1) * p[1] + M(2, 2) * p[2] + M(2, 3);
      if (!(z > 0.0f)) continue;
      // The nearest pixel, as the tracker's projective association takes it.
      const float pu = fx * x / z + cx + 0.5f, pv = fy * y / z + cy + 0.5f;
      if (!(pu >= 0.0f && pv >= 0.0f && pu < static_cast<float>(MW) && pv < static_cast<float>(MH))) continue;
      const float d = model.depth.at<float>(static_cast<int>(pv), static_cast<int>(pu));
      if (!(d > 0.0f)) continue;
      ++compared;
      if (behindSurface(z, d, margin)) ++behind;
    }
  }
  return {compared, behind};
}

}  // namespace instamap::tracking
