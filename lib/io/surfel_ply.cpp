#include "instamap/io/surfel_ply.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "instamap/core/error.hpp"
#include "instamap/util/atomic_file.hpp"
#include "instamap/util/input_file.hpp"
#include "ply_header.hpp"

namespace instamap::io {

std::size_t writeSurfelPly(const std::filesystem::path& file, const map::SurfelMap& m,
                           const std::function<bool(std::size_t)>& keep,
                           const std::function<Eigen::Vector3f(std::size_t)>& colour) {
  std::vector<std::size_t> ids;
  for (std::size_t i = 0; i < m.slots(); ++i)
    if (m.alive[i] && (!keep || keep(i))) ids.push_back(i);
  util::AtomicFile f(file);
  std::ostream& out = f.stream();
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
  f.write(buf.data(), buf.size());
  f.commit();
  return ids.size();
}

std::vector<Eigen::Vector3f> readPlyPoints(const std::filesystem::path& file) {
  std::ifstream in = util::openInputFile(file);
  const detail::PlyHeader h = detail::readPlyHeader(in, file);
  return detail::readPlyVertices(in, h, file);
}

SurfelCloud readSurfelPly(const std::filesystem::path& file) {
  std::ifstream in = util::openInputFile(file);
  const detail::PlyHeader h = detail::readPlyHeader(in, file);
  if (h.find("x") < 0 || h.find("y") < 0 || h.find("z") < 0) throw InputError(file, "vertices need x y z");
  auto cols = detail::readPlyColumns(in, h, file, {"x", "y", "z", "red", "green", "blue", "confidence", "instance", "p_o"});
  SurfelCloud c;
  const std::size_t n = h.vertices;
  c.position.resize(n);
  for (std::size_t i = 0; i < n; ++i) c.position[i] = {cols[0][i], cols[1][i], cols[2][i]};
  const bool rgb = !cols[3].empty() && !cols[4].empty() && !cols[5].empty();
  c.colour.assign(n, {128, 128, 128});
  for (std::size_t i = 0; rgb && i < n; ++i) {
    for (int k = 0; k < 3; ++k) {
      const float v = cols[3 + static_cast<std::size_t>(k)][i];
      if (!(v >= 0.0f && v <= 255.0f)) throw InputError(file, "vertex " + std::to_string(i) + " has a colour outside 0..255");
      c.colour[i][static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(v + 0.5f);
    }
  }
  c.confidence = std::move(cols[6]);
  if (!cols[7].empty()) {
    c.instance.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const float v = cols[7][i];
      if (!(v >= 0.0f && v < 16777216.0f) || v != std::floor(v)) {
        throw InputError(file, "vertex " + std::to_string(i) + " has an instance that is not a non-negative integer");
      }
      c.instance[i] = static_cast<std::int32_t>(v);
    }
  }
  c.p_o = std::move(cols[8]);
  return c;
}

}  // namespace instamap::io
