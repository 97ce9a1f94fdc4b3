#pragma once
/// PLY output of meshes.
#include <filesystem>

#include "instamap/core/mesh.hpp"

namespace instamap::io {

/// Writes an ASCII PLY triangle mesh; throws InputError.
void writeMeshPly(const std::filesystem::path& file, const TriangleMesh& mesh);

/// Reads an ASCII or binary little-endian PLY with float x y z vertices and an
/// optional face list; throws InputError naming the file.
TriangleMesh readMeshPly(const std::filesystem::path& file);

}  // namespace instamap::io
