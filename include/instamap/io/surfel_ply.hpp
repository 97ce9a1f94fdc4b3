#pragma once
/// Binary PLY of a surfel map, readable by PCL, MeshLab and CloudCompare:
/// x y z nx ny nz red green blue radius confidence instance p_o.
#include <filesystem>
#include <functional>
#include <vector>

#include "instamap/map/surfel_map.hpp"

namespace instamap::io {

/// Writes the live surfels accepted by `keep` (all when empty), with their
/// colour or, when given, colour(i) (RGB 0..255). The instance column is the
/// surfel's object instance (SurfelMap::objectInstance). Throws InputError.
std::size_t writeSurfelPly(const std::filesystem::path& file, const map::SurfelMap& map,
                           const std::function<bool(std::size_t)>& keep = {},
                           const std::function<Eigen::Vector3f(std::size_t)>& colour = {});

/// Positions of a binary little-endian or ASCII PLY point cloud (float, double,
/// uchar, char, short, ushort, int, uint vertex properties; x y z required).
/// Throws InputError naming the file.
std::vector<Eigen::Vector3f> readPlyPoints(const std::filesystem::path& file);

}  // namespace instamap::io
