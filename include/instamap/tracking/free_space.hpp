#pragma once
/// Free-space violations of an alignment: the share of live points that lie
/// well behind the model surface rendered along their ray. At the right pose
/// a live point sits on the model surface or in front of it (something new in
/// the way); behind it the sensor would have looked through a surface the map
/// holds, which a correct pose does not give (the map's surfaces are there
/// because the sensor saw them). A change of light leaves this share as it
/// is; a pose off by more than the surfaces' spacing raises it. Used by the
/// lost-frame test (loop::registrationProblem) next to the ICP residual.
#include <cstddef>

#include "instamap/core/pose.hpp"
#include "instamap/map/splat_renderer.hpp"
#include "instamap/preprocess/frame_preprocessor.hpp"

namespace instamap::tracking {

struct FreeSpaceCount {
  std::size_t compared = 0;  ///< live points whose ray meets a model surface
  std::size_t behind = 0;    ///< of them, farther than the surface by more than the margin
  double fraction() const { return compared ? static_cast<double>(behind) / static_cast<double>(compared) : 0.0; }
};

/// Whether a live point at depth `live_z` along a ray whose model surface is
/// at `model_z` (both metres, camera frame of the model) lies behind that
/// surface by more than `margin` x model_z (depth noise grows with depth).
inline bool behindSurface(float live_z, float model_z, float margin) { return live_z > model_z * (1.0f + margin); }

/// Counts, over the live level's valid vertices moved by `camera_to_world`
/// into the frame of `model_pose`, those that project onto a model pixel with
/// depth, and those of them behind it (behindSurface). The model level must
/// have the live level's size and intrinsics `K` (the renderer's levels do).
FreeSpaceCount countBehindModel(const preprocess::Level& live, const map::ModelLevel& model, const Pose& model_pose,
                                const Pose& camera_to_world, float margin);

}  // namespace instamap::tracking
