#include "instamap/io/ply.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "instamap/core/error.hpp"
#include "instamap/util/atomic_file.hpp"
#include "instamap/util/input_file.hpp"
#include "ply_header.hpp"

namespace instamap::io {

void writeMeshPly(const std::filesystem::path& file, const TriangleMesh& mesh) {
  util::AtomicFile f(file);
  std::ostream& out = f.stream();
  out << "ply\nformat ascii 1.0\ncomment instamap ground-truth model, world coordinates, metres\n"
      << "element vertex " << mesh.vertices.size() << "\nproperty float x\nproperty float y\nproperty float z\n"
      << "element face " << mesh.faces.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  out.precision(9);
  for (const auto& v : mesh.vertices) out << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
  for (const auto& t : mesh.faces) out << "3 " << t.x() << ' ' << t.y() << ' ' << t.z() << '\n';
  f.commit();
}

TriangleMesh readMeshPly(const std::filesystem::path& file) {
  std::ifstream in = util::openInputFile(file);
  const detail::PlyHeader h = detail::readPlyHeader(in, file);
  TriangleMesh mesh;
  mesh.vertices = detail::readPlyVertices(in, h, file);
  mesh.faces = detail::readPlyFaces(in, h, file);
  return mesh;
}

}  // namespace instamap::io
