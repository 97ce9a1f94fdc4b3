#include "ply_header.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>

#include "instamap/core/error.hpp"
#include "instamap/util/input_file.hpp"

namespace instamap::io::detail {

std::size_t plyTypeSize(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

int PlyHeader::find(const std::string& name) const {
  for (std::size_t i = 0; i < vertex.size(); ++i)
    if (vertex[i].name == name) return static_cast<int>(i);
  return -1;
}

PlyHeader readPlyHeader(std::istream& in, const std::filesystem::path& file) {
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0) throw InputError(file, "not a PLY file");
  PlyHeader h;
  enum class Element { None, Vertex, Face, Other } cur = Element::None;
  bool ended = false, have_format = false, seen_vertex = false, seen_face = false;
  std::size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line_no > 10000) throw InputError(file, "PLY header has no end_header within 10000 lines");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string w;
    ls >> w;
    if (w == "format") {
      std::string f;
      ls >> f;
      h.ascii = f == "ascii";
      if (!h.ascii && f != "binary_little_endian") throw InputError(file, line_no, "unsupported PLY format '" + f + "'");
      have_format = true;
    } else if (w == "element") {
      std::string name, count;
      ls >> name >> count;
      std::size_t n = 0;
      const auto r = std::from_chars(count.data(), count.data() + count.size(), n);
      if (count.empty() || r.ec != std::errc() || r.ptr != count.data() + count.size()) {
        throw InputError(file, line_no, "element '" + name + "' has no valid count ('" + count + "')");
      }
      if (name == "vertex") {
        if (seen_vertex || seen_face) throw InputError(file, line_no, "the vertex element must come first, once");
        cur = Element::Vertex;
        seen_vertex = true;
        h.vertices = n;
      } else if (name == "face") {
        if (seen_face) throw InputError(file, line_no, "more than one face element");
        cur = Element::Face;
        seen_face = true;
        h.faces = n;
      } else {
        if (n != 0) throw InputError(file, line_no, "unsupported PLY element '" + name + "' (only vertex and face)");
        cur = Element::Other;
      }
    } else if (w == "property") {
      std::string type;
      ls >> type;
      if (cur == Element::Vertex) {
        PlyProperty p;
        p.type = type;
        ls >> p.name;
        if (type == "list") throw InputError(file, line_no, "list properties of vertices are not supported");
        p.size = plyTypeSize(p.type);
        if (p.size == 0) throw InputError(file, line_no, "unsupported vertex property type '" + p.type + "'");
        if (h.vertex.size() >= 256) throw InputError(file, line_no, "more than 256 vertex properties");
        p.offset = h.vertex_record;
        h.vertex_record += p.size;
        h.vertex.push_back(p);
      } else if (cur == Element::Face) {
        std::string count_type, index_type, name;
        ls >> count_type >> index_type >> name;
        if (type != "list" || !h.face_count_type.empty() || plyTypeSize(count_type) == 0 ||
            plyTypeSize(index_type) == 0 || (name != "vertex_indices" && name != "vertex_index")) {
          throw InputError(file, line_no, "faces must have one property 'list <count type> <index type> vertex_indices'");
        }
        h.face_count_type = count_type;
        h.face_index_type = index_type;
      } else if (cur == Element::None) {
        throw InputError(file, line_no, "property before any element");
      }
    } else if (w == "end_header") {
      ended = true;
      break;
    } else if (!w.empty() && w != "comment" && w != "obj_info") {
      throw InputError(file, line_no, "unknown PLY header keyword '" + w + "'");
    }
  }
  if (!ended) throw InputError(file, "PLY header has no end_header");
  if (!have_format) throw InputError(file, "PLY header has no format line");
  if (h.faces > 0 && h.face_count_type.empty()) throw InputError(file, "the face element has no vertex_indices list");
  // The declared counts must fit in what is left of the file: at least one
  // byte per ASCII value plus its separator, the exact record size in binary.
  const long long left = util::remainingBytes(in);
  if (left >= 0) {
    const long double per_vertex = h.ascii ? 2.0L * static_cast<long double>(h.vertex.size())
                                           : static_cast<long double>(h.vertex_record);
    const long double per_face = h.ascii ? 8.0L
                                         : static_cast<long double>(plyTypeSize(h.face_count_type) +
                                                                    3 * plyTypeSize(h.face_index_type));
    const long double need = per_vertex * static_cast<long double>(h.vertices) +
                             per_face * static_cast<long double>(h.faces);
    if (need > static_cast<long double>(left)) {
      throw InputError(file, "header declares " + std::to_string(h.vertices) + " vertices and " +
                                 std::to_string(h.faces) + " faces, but the file has only " + std::to_string(left) +
                                 " bytes of data (truncated or a wrong count)");
    }
  }
  return h;
}

namespace {

/// The PLY scalar types, named once per property rather than per value.
enum class Scalar { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

Scalar scalarOf(const std::string& t) {
  if (t == "char" || t == "int8") return Scalar::Int8;
  if (t == "uchar" || t == "uint8") return Scalar::UInt8;
  if (t == "short" || t == "int16") return Scalar::Int16;
  if (t == "ushort" || t == "uint16") return Scalar::UInt16;
  if (t == "int" || t == "int32") return Scalar::Int32;
  if (t == "uint" || t == "uint32") return Scalar::UInt32;
  if (t == "float" || t == "float32") return Scalar::Float32;
  return Scalar::Float64;
}

/// One binary little-endian scalar of type `t` as a double.
double readScalar(const char* p, Scalar t) {
  auto get = [p](auto v) {
    std::memcpy(&v, p, sizeof v);
    return static_cast<double>(v);
  };
  switch (t) {
    case Scalar::Int8: return get(std::int8_t{});
    case Scalar::UInt8: return get(std::uint8_t{});
    case Scalar::Int16: return get(std::int16_t{});
    case Scalar::UInt16: return get(std::uint16_t{});
    case Scalar::Int32: return get(std::int32_t{});
    case Scalar::UInt32: return get(std::uint32_t{});
    case Scalar::Float32: return get(float{});
    case Scalar::Float64: break;
  }
  return get(double{});
}

/// Next ASCII token as a number; false at the end of the data or for text that
/// is not a number (NaN and infinity parse, and are caught by the callers).
bool readAsciiNumber(std::istream& in, double& v) {
  std::string tok;
  if (!(in >> tok)) return false;
  const char* b = tok.data();
  if (*b == '+') ++b;
  const auto r = std::from_chars(b, tok.data() + tok.size(), v);
  return r.ec == std::errc() && r.ptr == tok.data() + tok.size();
}

}  // namespace

namespace {

/// The vertex records, one at a time: next(i) reads vertex i (or throws
/// InputError naming it), value(k) is its property k as a double.
class VertexRows {
public:
  VertexRows(std::istream& in, const PlyHeader& h, const std::filesystem::path& file)
      : in_(in), h_(h), file_(file), row_(h.vertex_record), vals_(h.vertex.size()) {
    for (const PlyProperty& p : h.vertex) types_.push_back(scalarOf(p.type));
  }
  void next(std::size_t i) {
    if (h_.ascii) {
      for (auto& v : vals_) {
        if (!readAsciiNumber(in_, v)) {
          throw InputError(file_, in_ ? "vertex " + std::to_string(i) + " has a value that is not a number" : truncated(i));
        }
      }
    } else {
      in_.read(row_.data(), static_cast<std::streamsize>(row_.size()));
      if (!in_) throw InputError(file_, truncated(i));
    }
  }
  double value(int k) const {
    const std::size_t j = static_cast<std::size_t>(k);
    return h_.ascii ? vals_[j] : readScalar(row_.data() + h_.vertex[j].offset, types_[j]);
  }

private:
  std::string truncated(std::size_t i) const {
    return "truncated vertex data (vertex " + std::to_string(i) + " of " + std::to_string(h_.vertices) + ")";
  }
  std::istream& in_;
  const PlyHeader& h_;
  const std::filesystem::path& file_;
  std::vector<char> row_;
  std::vector<double> vals_;
  std::vector<Scalar> types_;  ///< of each vertex property
};

bool finiteCoordinate(double v) { return std::isfinite(v) && std::abs(v) <= 3e38; }

}  // namespace

std::vector<Eigen::Vector3f> readPlyVertices(std::istream& in, const PlyHeader& h, const std::filesystem::path& file) {
  const int ix = h.find("x"), iy = h.find("y"), iz = h.find("z");
  if (ix < 0 || iy < 0 || iz < 0) throw InputError(file, "vertices need x y z");
  std::vector<Eigen::Vector3f> pts(h.vertices);
  VertexRows rows(in, h, file);
  for (std::size_t i = 0; i < h.vertices; ++i) {
    rows.next(i);
    const double x = rows.value(ix), y = rows.value(iy), z = rows.value(iz);
    if (!finiteCoordinate(x) || !finiteCoordinate(y) || !finiteCoordinate(z)) {
      throw InputError(file, "vertex " + std::to_string(i) + " has a non-finite coordinate");
    }
    pts[i] = Eigen::Vector3d(x, y, z).cast<float>();
  }
  return pts;
}

std::vector<std::vector<float>> readPlyColumns(std::istream& in, const PlyHeader& h, const std::filesystem::path& file,
                                               const std::vector<std::string>& names) {
  std::vector<int> index;
  std::vector<std::vector<float>> cols(names.size());
  for (std::size_t c = 0; c < names.size(); ++c) {
    index.push_back(h.find(names[c]));
    if (index.back() >= 0) cols[c].resize(h.vertices);
  }
  VertexRows rows(in, h, file);
  for (std::size_t i = 0; i < h.vertices; ++i) {
    rows.next(i);
    for (std::size_t c = 0; c < names.size(); ++c) {
      if (index[c] < 0) continue;
      const double v = rows.value(index[c]);
      if (!finiteCoordinate(v)) throw InputError(file, "vertex " + std::to_string(i) + " has a non-finite " + names[c]);
      cols[c][i] = static_cast<float>(v);
    }
  }
  return cols;
}

std::vector<Eigen::Vector3i> readPlyFaces(std::istream& in, const PlyHeader& h, const std::filesystem::path& file) {
  std::vector<Eigen::Vector3i> faces;
  faces.reserve(h.faces);
  const std::size_t cs = plyTypeSize(h.face_count_type), is = plyTypeSize(h.face_index_type);
  const Scalar count_type = scalarOf(h.face_count_type), index_type = scalarOf(h.face_index_type);
  for (std::size_t i = 0; i < h.faces; ++i) {
    double n = 0, idx[3] = {0, 0, 0};
    bool ok = true;
    if (h.ascii) {
      ok = readAsciiNumber(in, n) && n == 3 && readAsciiNumber(in, idx[0]) && readAsciiNumber(in, idx[1]) &&
           readAsciiNumber(in, idx[2]);
    } else {
      char buf[8];
      in.read(buf, static_cast<std::streamsize>(cs));
      ok = static_cast<bool>(in);
      if (ok) n = readScalar(buf, count_type);
      ok = ok && n == 3;
      for (int k = 0; ok && k < 3; ++k) {
        in.read(buf, static_cast<std::streamsize>(is));
        ok = static_cast<bool>(in);
        if (ok) idx[k] = readScalar(buf, index_type);
      }
    }
    if (!ok) throw InputError(file, "face " + std::to_string(i) + ": truncated, or not a triangle");
    for (double v : idx) {
      if (!(v >= 0 && v < static_cast<double>(h.vertices)) || v != std::floor(v)) {
        throw InputError(file, "face " + std::to_string(i) + ": vertex index out of range");
      }
    }
    faces.emplace_back(static_cast<int>(idx[0]), static_cast<int>(idx[1]), static_cast<int>(idx[2]));
  }
  return faces;
}

}  // namespace instamap::io::detail
