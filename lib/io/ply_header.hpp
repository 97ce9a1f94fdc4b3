#pragma once
// Internal: the header of a PLY file, shared by the mesh and point readers.
#include <filesystem>
#include <istream>
#include <string>
#include <vector>

namespace instamap::io::detail {

struct PlyProperty {
  std::string name, type;
  std::size_t offset = 0, size = 0;  ///< within a binary vertex record
};

struct PlyHeader {
  bool ascii = false;
  std::size_t vertices = 0, faces = 0;
  std::vector<PlyProperty> vertex;  ///< vertex properties in file order (lists are not supported there)
  std::size_t vertex_record = 0;    ///< bytes of one binary vertex
  /// Index of a vertex property by name, -1 when absent.
  int find(const std::string& name) const;
};

/// Reads from the "ply" line to "end_header". ASCII or binary little-endian;
/// scalar vertex properties of the PLY types (char..double). Throws
/// InputError naming `file`.
PlyHeader readPlyHeader(std::istream& in, const std::filesystem::path& file);

}  // namespace instamap::io::detail
