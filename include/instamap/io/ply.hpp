#pragma once
/// PLY output of meshes.
#include <filesystem>

#include "instamap/core/mesh.hpp"

namespace instamap::io {

/// Writes an ASCII PLY triangle mesh; throws InputError.
void writeMeshPly(const std::filesystem::path& file, const TriangleMesh& mesh);

/// Reads an ASCII or binary little-endian PLY with x y z vertices (any scalar
/// type) and an optional triangle list; throws InputError naming the file.
TriangleMesh readMeshPly(const std::filesystem::path& file);

}  // namespace instamap::io
