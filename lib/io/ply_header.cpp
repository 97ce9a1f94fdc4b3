#include "ply_header.hpp"

#include <sstream>

#include "instamap/core/error.hpp"

namespace instamap::io::detail {
namespace {

std::size_t typeSize(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

}  // namespace

int PlyHeader::find(const std::string& name) const {
  for (std::size_t i = 0; i < vertex.size(); ++i)
    if (vertex[i].name == name) return static_cast<int>(i);
  return -1;
}

PlyHeader readPlyHeader(std::istream& in, const std::filesystem::path& file) {
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0) throw InputError(file, "not a PLY file");
  PlyHeader h;
  bool in_vertex = false, ended = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string w;
    ls >> w;
    if (w == "format") {
      std::string f;
      ls >> f;
      h.ascii = f == "ascii";
      if (!h.ascii && f != "binary_little_endian") throw InputError(file, "unsupported PLY format " + f);
    } else if (w == "element") {
      std::string name;
      std::size_t n = 0;
      ls >> name >> n;
      in_vertex = name == "vertex";
      if (in_vertex) h.vertices = n;
      if (name == "face") h.faces = n;
    } else if (w == "property" && in_vertex) {
      PlyProperty p;
      ls >> p.type >> p.name;
      p.size = typeSize(p.type);
      if (p.size == 0) throw InputError(file, "unsupported vertex property type " + p.type);
      p.offset = h.vertex_record;
      h.vertex_record += p.size;
      h.vertex.push_back(p);
    } else if (w == "end_header") {
      ended = true;
      break;
    }
  }
  if (!ended) throw InputError(file, "PLY header has no end_header");
  return h;
}

}  // namespace instamap::io::detail
