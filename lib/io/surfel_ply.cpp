#include "instamap/io/surfel_ply.hpp"

#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "instamap/core/error.hpp"
#include "ply_header.hpp"

namespace instamap::io {

std::size_t writeSurfelPly(const std::filesystem::path& file, const map::SurfelMap& m,
                           const std::function<bool(std::size_t)>& keep,
                           const std::function<Eigen::Vector3f(std::size_t)>& colour) {
  std::vector<std::size_t> ids;
  for (std::size_t i = 0; i < m.slots(); ++i)
    if (m.alive[i] && (!keep || keep(i))) ids.push_back(i);
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(file, "cannot open for writing");
  out << "ply\nformat binary_little_endian 1.0\ncomment instamap surfel map\nelement vertex " << ids.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
         "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float radius\nproperty float confidence\n"
         "property int instance\nproperty float p_o\nend_header\n";
  constexpr std::size_t kRecord = 6 * 4 + 3 + 4 * 4;
  std::vector<char> buf(kRecord * ids.size());
  char* p = buf.data();
  auto put = [&p](const void* src, std::size_t n) {
    std::memcpy(p, src, n);
    p += n;
  };
  for (const std::size_t i : ids) {
    put(m.position[i].data(), 12);
    put(m.normal[i].data(), 12);
    const Eigen::Vector3f rgb = colour ? colour(i) : m.colour[i];
    for (int k = 0; k < 3; ++k) {
      const float c = rgb[k];
      const auto b = static_cast<unsigned char>(c < 0 ? 0 : c > 255 ? 255 : c + 0.5f);
      put(&b, 1);
    }
    put(&m.radius[i], 4);
    put(&m.confidence[i], 4);
    const std::int32_t inst = m.objectInstance(i);
    put(&inst, 4);
    put(&m.p_object[i], 4);
  }
  out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
  if (!out) throw InputError(file, "write failed");
  return ids.size();
}

std::vector<Eigen::Vector3f> readPlyPoints(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file, std::filesystem::exists(file) ? "cannot open PLY file" : "file not found");
  const detail::PlyHeader h = detail::readPlyHeader(in, file);
  const int ix = h.find("x"), iy = h.find("y"), iz = h.find("z");
  if (ix < 0 || iy < 0 || iz < 0) throw InputError(file, "vertices need x y z");
  auto isFloat = [](const std::string& t) { return t == "float" || t == "float32"; };
  auto isDouble = [](const std::string& t) { return t == "double" || t == "float64"; };
  for (int k : {ix, iy, iz}) {
    const std::string& t = h.vertex[static_cast<std::size_t>(k)].type;
    if (!isFloat(t) && !isDouble(t)) throw InputError(file, "x y z must be float or double");
  }
  const bool ascii = h.ascii;
  const std::size_t n = h.vertices, record = h.vertex_record;
  const int props = static_cast<int>(h.vertex.size());
  std::string line;
  std::vector<Eigen::Vector3f> pts(n);
  std::vector<char> row(record);
  std::vector<double> vals(static_cast<std::size_t>(props));
  for (std::size_t i = 0; i < n; ++i) {
    if (ascii) {
      if (!std::getline(in, line)) throw InputError(file, "truncated vertex data");
      std::istringstream ls(line);
      for (auto& v : vals) ls >> v;
      if (!ls) throw InputError(file, "bad vertex line " + std::to_string(i));
      pts[i] = Eigen::Vector3d(vals[static_cast<std::size_t>(ix)], vals[static_cast<std::size_t>(iy)], vals[static_cast<std::size_t>(iz)]).cast<float>();
      continue;
    }
    in.read(row.data(), static_cast<std::streamsize>(record));
    if (!in) throw InputError(file, "truncated vertex data");
    float xyz[3];
    const int idx[3] = {ix, iy, iz};
    for (int k = 0; k < 3; ++k) {
      const detail::PlyProperty& p = h.vertex[static_cast<std::size_t>(idx[k])];
      if (isFloat(p.type)) {
        std::memcpy(&xyz[k], row.data() + p.offset, 4);
      } else {
        double d;
        std::memcpy(&d, row.data() + p.offset, 8);
        xyz[k] = static_cast<float>(d);
      }
    }
    pts[i] = {xyz[0], xyz[1], xyz[2]};
  }
  return pts;
}

}  // namespace instamap::io
