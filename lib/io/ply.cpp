#include "instamap/io/ply.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "instamap/core/error.hpp"
#include "ply_header.hpp"

namespace instamap::io {

void writeMeshPly(const std::filesystem::path& file, const TriangleMesh& mesh) {
  std::ofstream out(file, std::ios::trunc);
  if (!out) throw InputError(file, "cannot open for writing");
  out << "ply\nformat ascii 1.0\ncomment instamap ground-truth model, world coordinates, metres\n"
      << "element vertex " << mesh.vertices.size() << "\nproperty float x\nproperty float y\nproperty float z\n"
      << "element face " << mesh.faces.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  out.precision(9);
  for (const auto& v : mesh.vertices) out << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
  for (const auto& f : mesh.faces) out << "3 " << f.x() << ' ' << f.y() << ' ' << f.z() << '\n';
  if (!out) throw InputError(file, "write failed");
}

TriangleMesh readMeshPly(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file, std::filesystem::exists(file) ? "cannot open file" : "file not found");
  const detail::PlyHeader h = detail::readPlyHeader(in, file);
  for (const auto& p : h.vertex)
    if (p.type != "float" && p.type != "float32") throw InputError(file, "only float vertex properties are supported");
  if (h.vertex.size() < 3) throw InputError(file, "vertices need x y z");
  const bool ascii = h.ascii;
  const std::size_t nv = h.vertices, nf = h.faces;
  const int vertex_props = static_cast<int>(h.vertex.size());
  TriangleMesh mesh;
  mesh.vertices.resize(nv);
  std::vector<float> row(static_cast<std::size_t>(vertex_props));
  for (std::size_t i = 0; i < nv; ++i) {
    if (ascii) {
      for (auto& x : row) in >> x;
    } else {
      in.read(reinterpret_cast<char*>(row.data()), static_cast<std::streamsize>(row.size() * sizeof(float)));
    }
    if (!in) throw InputError(file, "truncated vertex data");
    mesh.vertices[i] = {row[0], row[1], row[2]};
  }
  for (std::size_t i = 0; i < nf; ++i) {
    int n = 0, a = 0, b = 0, c = 0;
    if (ascii) {
      in >> n >> a >> b >> c;
    } else {
      unsigned char cnt = 0;
      in.read(reinterpret_cast<char*>(&cnt), 1);
      n = cnt;
      int idx[3];
      in.read(reinterpret_cast<char*>(idx), sizeof idx);
      a = idx[0], b = idx[1], c = idx[2];
    }
    if (!in || n != 3) throw InputError(file, "truncated or non-triangle face data");
    if (a < 0 || b < 0 || c < 0 || static_cast<std::size_t>(std::max({a, b, c})) >= nv) {
      throw InputError(file, "face index out of range");
    }
    mesh.faces.emplace_back(a, b, c);
  }
  return mesh;
}

}  // namespace instamap::io
