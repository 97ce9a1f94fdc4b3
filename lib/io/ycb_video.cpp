#include "instamap/io/ycb_video.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <set>

#include <matio.h>
#include <zlib.h>
#include <opencv2/imgcodecs.hpp>

#include "instamap/core/error.hpp"
#include "instamap/io/image_file.hpp"
#include "instamap/util/input_file.hpp"

namespace fs = std::filesystem;

namespace instamap::io {
namespace {

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFree {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};

/// A numeric variable as doubles in column-major order, with its dimensions.
std::vector<double> readNumeric(mat_t* mat, const fs::path& file, const char* name, std::vector<std::size_t>& dims) {
  std::unique_ptr<matvar_t, VarFree> v(Mat_VarRead(mat, name));
  if (!v) throw InputError(file, std::string("variable '") + name + "' not found");
  if (v->isComplex) throw InputError(file, std::string("variable '") + name + "' is complex");
  if (v->rank < 0 || v->rank > 8 || (v->rank > 0 && !v->dims)) throw InputError(file, std::string("variable '") + name + "' has bad dimensions");
  dims.assign(v->dims, v->dims + v->rank);
  std::size_t n = 1;
  for (std::size_t d : dims) {
    if (d != 0 && n > (std::size_t{1} << 24) / d) throw InputError(file, std::string("variable '") + name + "' is too large");
    n *= d;
  }
  if (n > 0 && (!v->data || v->data_size <= 0 || v->nbytes < n * static_cast<std::size_t>(v->data_size))) {
    throw InputError(file, std::string("variable '") + name + "' has no data or less data than its dimensions");
  }
  std::vector<double> out(n);
  auto copy = [&](auto* p) {
    if (n > 0 && static_cast<std::size_t>(v->data_size) != sizeof(*p)) {
      throw InputError(file, std::string("variable '") + name + "' has an element size that does not match its class");
    }
    for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<double>(p[i]);
  };
  switch (v->class_type) {
    case MAT_C_DOUBLE: copy(static_cast<const double*>(v->data)); break;
    case MAT_C_SINGLE: copy(static_cast<const float*>(v->data)); break;
    case MAT_C_UINT8: copy(static_cast<const std::uint8_t*>(v->data)); break;
    case MAT_C_INT8: copy(static_cast<const std::int8_t*>(v->data)); break;
    case MAT_C_UINT16: copy(static_cast<const std::uint16_t*>(v->data)); break;
    case MAT_C_INT16: copy(static_cast<const std::int16_t*>(v->data)); break;
    case MAT_C_UINT32: copy(static_cast<const std::uint32_t*>(v->data)); break;
    case MAT_C_INT32: copy(static_cast<const std::int32_t*>(v->data)); break;
    default: throw InputError(file, std::string("variable '") + name + "' is not numeric");
  }
  for (double x : out)
    if (!std::isfinite(x)) throw InputError(file, std::string("variable '") + name + "' has non-finite values");
  return out;
}

cv::Mat readImage(const fs::path& file, int type, const char* what) {
  const cv::Mat m = io::readImage(file, cv::IMREAD_UNCHANGED, what);
  if (m.type() != type) throw InputError(file, std::string(what) + " has the wrong pixel type");
  return m;
}

/// Largest variable accepted (elements): YCB-Video's largest, vertmap, has 921,600.
constexpr std::uint64_t kMaxElements = std::uint64_t{1} << 22;

std::uint32_t le32(const unsigned char* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 | static_cast<std::uint32_t>(p[2]) << 16 |
         static_cast<std::uint32_t>(p[3]) << 24;
}

/// Checks a miMATRIX element's header (`m` holds at least its first bytes):
/// the dimensions must be non-negative, their product bounded, and no larger
/// than the bytes the element holds (each value takes at least one byte).
void checkMatrixHeader(const fs::path& file, const unsigned char* m, std::size_t have, std::uint64_t element_bytes) {
  // tag(8) | array flags: tag(8) + 8 bytes | dimensions: tag(8) + 4 bytes each
  if (have < 32) throw InputError(file, "MATLAB variable header is truncated");
  // Array flags: one miUINT32 pair; the class must be a numeric or char array
  // (YCB-Video's are): sparse, cell and struct arrays make matio allocate
  // from further declared sizes.
  if (le32(m + 8) != 6 || le32(m + 12) != 8) throw InputError(file, "MATLAB variable has malformed array flags");
  const unsigned cls = m[16];
  if (cls != 4 && (cls < 6 || cls > 15)) throw InputError(file, "MATLAB variable is not a numeric array");
  std::uint32_t dims_type = le32(m + 24), dims_bytes = 0;
  const unsigned char* dims = nullptr;
  const bool small_dims = (dims_type >> 16) != 0;
  if (small_dims) {  // small data element: size in the upper half, data packed in the tag
    dims_bytes = dims_type >> 16;
    dims_type &= 0xFFFF;
    dims = m + 28;
    if (dims_bytes > 4) throw InputError(file, "MATLAB variable has a malformed dimensions field");
  } else {
    dims_bytes = le32(m + 28);
    dims = m + 32;
    if (dims_bytes > 64 || 32 + static_cast<std::size_t>(dims_bytes) > have) {
      throw InputError(file, "MATLAB variable has too many dimensions");
    }
  }
  if (dims_type != 5 || dims_bytes % 4 != 0) throw InputError(file, "MATLAB variable has a malformed dimensions field");
  std::uint64_t n = 1;
  for (std::uint32_t k = 0; k < dims_bytes / 4; ++k) {
    const auto d = static_cast<std::int32_t>(le32(dims + 4 * k));
    if (d < 0) throw InputError(file, "MATLAB variable has a negative dimension");
    n *= static_cast<std::uint64_t>(d);
    if (n > kMaxElements) throw InputError(file, "MATLAB variable is too large (more than 2^22 values)");
  }
  if (n > element_bytes) throw InputError(file, "MATLAB variable declares more values than it stores");
  // The name sub-element follows the dimensions (8-byte aligned): matio
  // allocates its declared size, so it must be a real name's (fuzz_ycb_meta).
  const std::size_t name_at = small_dims ? 32 : 32 + ((dims_bytes + 7) & ~7u);
  // Every variable holds its name's tag: matio reads it even past the
  // element's end, from whatever follows (a name of 4 GB, fuzz_ycb_meta).
  if (name_at + 8 > 8 + element_bytes) throw InputError(file, "MATLAB variable header is truncated");
  if (name_at + 8 > have) return;  // not within the inflated header: matio bounds it by the element's size
  const std::uint32_t name_tag = le32(m + name_at);
  const std::uint32_t name_bytes = name_tag >> 16 ? name_tag >> 16 : le32(m + name_at + 4);
  if (name_bytes > 256 || name_bytes > element_bytes) throw InputError(file, "MATLAB variable has a malformed name");
  // The real part's tag follows the name: its size is bounded by the values.
  const std::size_t data_at = name_tag >> 16 ? name_at + 8 : name_at + 8 + ((name_bytes + 7) & ~7u);
  if (data_at + 8 > have) return;
  const std::uint32_t data_tag = le32(m + data_at);
  const std::uint64_t data_bytes = data_tag >> 16 ? data_tag >> 16 : le32(m + data_at + 4);
  if (data_bytes > 8 * n + 8 || data_bytes > element_bytes) {
    throw InputError(file, "MATLAB variable stores more bytes than its values need");
  }
}

/// A structural check of a MAT v5 file before matio reads it: matio trusts
/// the sizes a file declares and allocates them (a 591-byte file asked for
/// 3.8 GB), so every top-level variable's sizes are checked against the file.
void checkMat5(const fs::path& file) {
  const std::string bytes = util::readInputFile(file);
  const auto* d = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t size = bytes.size();
  if (size < 128 || d[126] != 'I' || d[127] != 'M') {
    throw InputError(file, "not a little-endian MATLAB v5 file (MAT-file header missing)");
  }
  // The version word must be 0x0100: matio opens 0x0200 as MATLAB v7.3
  // (HDF5) and reads any other as a MATLAB v4 file, allocating the name
  // length the v4 header declares (745 MB from a 160-byte file, CI fuzz
  // step 2026-12-21).
  const unsigned version = d[124] | d[125] << 8;
  if (version == 0x0200) throw InputError(file, "MATLAB v7.3 (HDF5) files are not supported: save it with -v7");
  if (version != 0x0100) throw InputError(file, "not a MATLAB v5 file (version word is not 0x0100)");
  std::size_t p = 128;
  while (p + 8 <= size) {
    const std::uint32_t type = le32(d + p);
    const std::uint64_t n = le32(d + p + 4);
    if (type >> 16) throw InputError(file, "MATLAB file has a malformed top-level element");
    if (n > size - p - 8) throw InputError(file, "MATLAB variable runs past the end of the file (truncated?)");
    const unsigned char* body = d + p + 8;
    if (type == 14) {  // miMATRIX
      checkMatrixHeader(file, d + p, static_cast<std::size_t>(8 + n), n);
    } else if (type == 15) {  // miCOMPRESSED: inflate the variable's header only
      // 512 bytes hold the longest header checked: dimensions (64 bytes),
      // a 256-byte name and the real part's tag end by byte 368.
      unsigned char head[512] = {};
      z_stream z{};
      if (inflateInit(&z) != Z_OK) throw InputError(file, "cannot inflate a compressed MATLAB variable");
      z.next_in = const_cast<unsigned char*>(body);
      z.avail_in = static_cast<uInt>(n);
      z.next_out = head;
      z.avail_out = sizeof head;
      const int rc = inflate(&z, Z_SYNC_FLUSH);
      const std::size_t got = sizeof head - z.avail_out;
      inflateEnd(&z);
      if (rc != Z_OK && rc != Z_STREAM_END) throw InputError(file, "compressed MATLAB variable is corrupt");
      if (got < 8 || le32(head) != 14) throw InputError(file, "compressed MATLAB element is not a variable");
      checkMatrixHeader(file, head, got, le32(head + 4));
    }
    p += 8 + static_cast<std::size_t>(n);
    if (type != 15) p = (p + 7) & ~std::size_t{7};  // uncompressed elements are 8-byte aligned
  }
}

}  // namespace

YcbMeta readYcbMeta(const fs::path& file) {
  if (!fs::exists(file)) throw InputError(file, "meta file not found");
  checkMat5(file);
  std::unique_ptr<mat_t, MatCloser> mat(Mat_Open(file.string().c_str(), MAT_ACC_RDONLY));
  if (!mat) throw InputError(file, "not a readable MATLAB file");
  YcbMeta meta;
  std::vector<std::size_t> dims;
  const std::vector<double> K = readNumeric(mat.get(), file, "intrinsic_matrix", dims);
  if (dims != std::vector<std::size_t>{3, 3}) throw InputError(file, "intrinsic_matrix must be 3x3");
  // Column-major: K(r, c) = K[c * 3 + r].
  meta.K = {K[0], K[4], K[6], K[7]};
  if (!(meta.K.fx > 0 && meta.K.fy > 0)) throw InputError(file, "intrinsic_matrix has non-positive focal lengths");
  const std::vector<double> f = readNumeric(mat.get(), file, "factor_depth", dims);
  if (f.size() != 1 || !(f[0] > 0)) throw InputError(file, "factor_depth must be one positive number");
  meta.factor_depth = f[0];
  const std::vector<double> cls = readNumeric(mat.get(), file, "cls_indexes", dims);
  for (double c : cls) {
    if (c < 1 || c > 255 || c != std::floor(c)) throw InputError(file, "cls_indexes must be integers in 1..255");
    meta.cls_indexes.push_back(static_cast<int>(c));
  }
  const std::vector<double> poses = readNumeric(mat.get(), file, "poses", dims);
  const std::size_t n = dims.size() == 3 ? dims[2] : (dims.size() == 2 ? 1 : 0);
  if (dims.size() < 2 || dims[0] != 3 || dims[1] != 4 || n != meta.cls_indexes.size())
    throw InputError(file, "poses must be 3x4xN with N = number of cls_indexes");
  for (std::size_t k = 0; k < n; ++k) {
    Eigen::Matrix<double, 3, 4> P;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 3; ++r) P(r, c) = poses[k * 12 + static_cast<std::size_t>(c) * 3 + static_cast<std::size_t>(r)];
    meta.poses.push_back(P);
  }
  return meta;
}

YcbSequence YcbSequence::open(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw InputError(dir, "YCB-Video folder not found");
  YcbSequence s;
  s.dir_ = dir;
  const std::string suffix = "-color.png";
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      s.stems_.push_back(name.substr(0, name.size() - suffix.size()));
  }
  std::sort(s.stems_.begin(), s.stems_.end());
  if (s.stems_.empty()) throw InputError(dir, "no NNNNNN-color.png frames");
  return s;
}

YcbFrame YcbSequence::load(std::size_t i) const {
  YcbFrame f;
  f.stem = stems_.at(i);
  const fs::path base = dir_ / f.stem;
  const fs::path rgb = base.string() + "-color.png", depth = base.string() + "-depth.png",
                 label = base.string() + "-label.png", meta = base.string() + "-meta.mat";
  f.rgb = readImage(rgb, CV_8UC3, "colour image");
  f.depth = readImage(depth, CV_16UC1, "depth image");
  const cv::Mat l8 = readImage(label, CV_8UC1, "label image");
  if (f.depth.size() != f.rgb.size()) throw InputError(depth, "size differs from the colour image's");
  if (l8.size() != f.rgb.size()) throw InputError(label, "size differs from the colour image's");
  l8.convertTo(f.labels, CV_16U);
  f.meta = readYcbMeta(meta);
  if (f.meta.K.cx <= 0 || f.meta.K.cx >= f.rgb.cols || f.meta.K.cy <= 0 || f.meta.K.cy >= f.rgb.rows)
    throw InputError(meta, "principal point outside the image");
  const std::set<int> listed(f.meta.cls_indexes.begin(), f.meta.cls_indexes.end());
  for (int v = 0; v < l8.rows; ++v)
    for (int u = 0; u < l8.cols; ++u) {
      const int c = l8.at<std::uint8_t>(v, u);
      if (c != 0 && !listed.count(c))
        throw InputError(label, "label " + std::to_string(c) + " is not in cls_indexes of " + meta.filename().string());
    }
  return f;
}

}  // namespace instamap::io
