#pragma once
/// Choice of intrinsics and depth scale for a sequence folder.
#include <filesystem>
#include <optional>

#include "instamap/core/camera.hpp"

namespace instamap::io {

struct CameraOverrides {
  std::optional<Intrinsics> intrinsics;      ///< --intrinsics fx,fy,cx,cy
  std::optional<double> depth_units_per_metre;  ///< --depth-scale
};

/// First match wins: overrides; `camera.txt` in the folder
/// (`fx fy cx cy [depth_units_per_m]`); a folder name containing freiburg1/2/3
/// (TUM's published values); else 525 525 319.5 239.5 and 5000 units per metre.
/// Throws InputError for an unreadable or malformed camera.txt or bad values.
CameraModel resolveCamera(const std::filesystem::path& sequence_dir,
                          const CameraOverrides& overrides = {});

/// Parses "fx,fy,cx,cy"; throws InputError("--intrinsics", ...).
Intrinsics parseIntrinsicsFlag(const std::string& text);

}  // namespace instamap::io
