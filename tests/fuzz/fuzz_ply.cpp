// libFuzzer target: the PLY readers (ASCII and binary little-endian), both the
// mesh reader (ground-truth models), the point reader (objects/*.ply) and the
// surfel reader (map.ply, read by instamap view).
#include "fuzz_support.hpp"
#include "instamap/core/error.hpp"
#include "instamap/io/ply.hpp"
#include "instamap/io/surfel_ply.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = instamap::fuzz::writeInput("m.ply", data, size);
  try {
    const auto mesh = instamap::io::readMeshPly(file);
    for (const auto& f : mesh.faces)
      for (int k = 0; k < 3; ++k)
        if (f[k] < 0 || static_cast<std::size_t>(f[k]) >= mesh.vertices.size()) __builtin_trap();
  } catch (const instamap::InputError&) {
  }
  try {
    const auto pts = instamap::io::readPlyPoints(file);
    for (const auto& p : pts)
      if (!p.allFinite()) __builtin_trap();
  } catch (const instamap::InputError&) {
  }
  try {
    const auto c = instamap::io::readSurfelPly(file);
    if (c.colour.size() != c.size() || (!c.instance.empty() && c.instance.size() != c.size())) __builtin_trap();
    for (const auto& p : c.position)
      if (!p.allFinite()) __builtin_trap();
    for (const auto v : c.instance)
      if (v < 0) __builtin_trap();
  } catch (const instamap::InputError&) {
  }
  return 0;
}
