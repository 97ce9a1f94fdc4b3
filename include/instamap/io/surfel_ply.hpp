#pragma once
/// Binary PLY of a surfel map, readable by PCL, MeshLab and CloudCompare:
/// x y z nx ny nz red green blue radius confidence instance p_o.
#include <array>
#include <cstdint>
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

/// A surfel PLY read back (structure of arrays, one entry per vertex).
struct SurfelCloud {
  std::vector<Eigen::Vector3f> position;
  std::vector<std::array<std::uint8_t, 3>> colour;  ///< RGB; grey when the file has none
  std::vector<float> confidence;                    ///< empty when the file has none
  std::vector<std::int32_t> instance;               ///< object instance, 0 = background; empty when absent
  std::vector<float> p_o;                           ///< non-background probability; empty when absent
  std::size_t size() const { return position.size(); }
};

/// Reads a PLY written by writeSurfelPly (or any point PLY with x y z; red
/// green blue, confidence, instance and p_o are read when present). Throws
/// InputError naming the file: bad header, truncated data, non-finite values,
/// colours outside 0..255, instances that are not non-negative integers.
SurfelCloud readSurfelPly(const std::filesystem::path& file);

}  // namespace instamap::io
