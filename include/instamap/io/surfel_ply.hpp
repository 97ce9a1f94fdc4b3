#pragma once
/// Binary PLY of a surfel map, readable by PCL, MeshLab and CloudCompare:
/// x y z nx ny nz red green blue radius confidence instance p_o.
#include <filesystem>
#include <functional>

#include "instamap/map/surfel_map.hpp"

namespace instamap::io {

/// Writes the live surfels accepted by `keep` (all when empty). Throws InputError.
std::size_t writeSurfelPly(const std::filesystem::path& file, const map::SurfelMap& map,
                           const std::function<bool(std::size_t)>& keep = {});

}  // namespace instamap::io
