#pragma once
// Internal: the header of a PLY file, shared by the mesh and point readers.
#include <filesystem>
#include <istream>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace instamap::io::detail {

struct PlyProperty {
  std::string name, type;
  std::size_t offset = 0, size = 0;  ///< within a binary vertex record
};

struct PlyHeader {
  bool ascii = false;
  std::size_t vertices = 0, faces = 0;
  /// The face element's one list property: count and index types ("uchar", "int").
  std::string face_count_type, face_index_type;
  std::vector<PlyProperty> vertex;  ///< vertex properties in file order (lists are not supported there)
  std::size_t vertex_record = 0;    ///< bytes of one binary vertex
  /// Index of a vertex property by name, -1 when absent.
  int find(const std::string& name) const;
};

/// Reads from the "ply" line to "end_header". ASCII or binary little-endian;
/// scalar vertex properties of the PLY types (char..double); elements other
/// than vertex and face must be empty. Checks that the file is long enough for
/// the counts the header declares (so a forged count cannot allocate
/// gigabytes). Throws InputError naming `file`.
PlyHeader readPlyHeader(std::istream& in, const std::filesystem::path& file);
/// The x y z of every vertex (any scalar types; values converted to float).
/// Throws InputError for truncated data, unparsable ASCII values and
/// non-finite coordinates, naming the vertex.
std::vector<Eigen::Vector3f> readPlyVertices(std::istream& in, const PlyHeader& h, const std::filesystem::path& file);
/// The values of the named vertex properties, one column per name (converted
/// to float), for every vertex; a name that is absent gives an empty column.
/// Throws InputError for truncated data and unparsable ASCII values, naming
/// the vertex, and for a non-finite value of any returned column.
std::vector<std::vector<float>> readPlyColumns(std::istream& in, const PlyHeader& h, const std::filesystem::path& file,
                                               const std::vector<std::string>& names);
/// The faces (triangles only), each index checked against the vertex count.
std::vector<Eigen::Vector3i> readPlyFaces(std::istream& in, const PlyHeader& h, const std::filesystem::path& file);
/// Bytes of one value of a PLY scalar type, 0 for an unknown type.
std::size_t plyTypeSize(const std::string& type);

}  // namespace instamap::io::detail
