// Writes the binary seed inputs of the fuzz targets that cannot be kept as
// text: a valid YCB-Video style meta.mat (MATLAB v5) and binary PLY files.
//   fuzz_make_seeds OUT_DIR   (creates OUT_DIR/ycb_meta/, OUT_DIR/ply/)
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include <matio.h>

namespace fs = std::filesystem;

namespace {

bool writeVar(mat_t* mat, const char* name, std::size_t rank, std::size_t* dims, double* data) {
  matvar_t* v = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, static_cast<int>(rank), dims, data, 0);
  if (!v) return false;
  const int rc = Mat_VarWrite(mat, v, MAT_COMPRESSION_NONE);
  Mat_VarFree(v);
  return rc == 0;
}

bool writeMeta(const fs::path& file, int objects) {
  mat_t* mat = Mat_CreateVer(file.c_str(), nullptr, MAT_FT_MAT5);
  if (!mat) return false;
  double K[9] = {1066.778, 0, 0, 0, 1067.487, 0, 312.9869, 241.3109, 1};  // column-major
  std::size_t dk[2] = {3, 3};
  double f = 10000;
  std::size_t d1[2] = {1, 1};
  double cls[8] = {1, 4, 6, 10, 15, 19, 20, 21};
  std::size_t dc[2] = {static_cast<std::size_t>(objects), 1};
  double poses[3 * 4 * 8] = {};
  for (int n = 0; n < objects; ++n)
    for (int k = 0; k < 3; ++k) poses[n * 12 + k * 3 + k] = 1.0;  // identity rotations, zero translation
  std::size_t dp[3] = {3, 4, static_cast<std::size_t>(objects)};
  const bool ok = writeVar(mat, "intrinsic_matrix", 2, dk, K) && writeVar(mat, "factor_depth", 2, d1, &f) &&
                  writeVar(mat, "cls_indexes", 2, dc, cls) && writeVar(mat, "poses", objects > 1 ? 3 : 2, dp, poses);
  Mat_Close(mat);
  return ok;
}

void writeBinaryPly(const fs::path& file, bool with_faces) {
  std::ofstream out(file, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      << "property uchar red\n";
  if (with_faces) out << "element face 1\nproperty list uchar int vertex_indices\n";
  out << "end_header\n";
  const float v[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  for (const auto& p : v) {
    out.write(reinterpret_cast<const char*>(p), sizeof p);
    const unsigned char r = 200;
    out.write(reinterpret_cast<const char*>(&r), 1);
  }
  if (with_faces) {
    const unsigned char n = 3;
    const std::int32_t idx[3] = {0, 1, 2};
    out.write(reinterpret_cast<const char*>(&n), 1);
    out.write(reinterpret_cast<const char*>(idx), sizeof idx);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds OUT_DIR\n");
    return 2;
  }
  const fs::path out(argv[1]);
  fs::create_directories(out / "ycb_meta");
  fs::create_directories(out / "ply");
  if (!writeMeta(out / "ycb_meta" / "one_object.mat", 1) || !writeMeta(out / "ycb_meta" / "three_objects.mat", 3)) {
    std::fprintf(stderr, "fuzz_make_seeds: cannot write meta.mat seeds\n");
    return 1;
  }
  writeBinaryPly(out / "ply" / "binary_points.ply", false);
  writeBinaryPly(out / "ply" / "binary_mesh.ply", true);
  return 0;
}
