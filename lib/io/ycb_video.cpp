#include "instamap/io/ycb_video.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <set>

#include <matio.h>
#include <opencv2/imgcodecs.hpp>

#include "instamap/core/error.hpp"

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
  dims.assign(v->dims, v->dims + v->rank);
  std::size_t n = 1;
  for (std::size_t d : dims) n *= d;
  std::vector<double> out(n);
  auto copy = [&](auto* p) {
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
  if (!fs::exists(file)) throw InputError(file, std::string(what) + " not found");
  cv::Mat m = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  if (m.empty()) throw InputError(file, std::string("cannot decode ") + what);
  if (m.type() != type) throw InputError(file, std::string(what) + " has the wrong pixel type");
  return m;
}

}  // namespace

YcbMeta readYcbMeta(const fs::path& file) {
  if (!fs::exists(file)) throw InputError(file, "meta file not found");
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
