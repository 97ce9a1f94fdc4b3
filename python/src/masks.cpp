#include "masks.hpp"

#include <pybind11/pybind11.h>

namespace instamap::python {

namespace py = pybind11;

void convertMasks(const std::vector<FloatMask>& pending, io::FramePredictions& fp, std::vector<cv::Mat>& pool) {
  constexpr float kRoundMagic = 12582912.0f;
  if (pending.empty()) return;
  const int h = pending[0].p.rows, w = pending[0].p.cols;
  if (pool.size() < pending.size()) pool.resize(pending.size());
  for (std::size_t k = 0; k < pending.size(); ++k) {
    pool[k].create(h, w, CV_8UC1);  // no-op once the size is right
    fp.instances[pending[k].instance].mask = pool[k];
  }
  const int rows = static_cast<int>(pending.size()) * h;
  std::vector<unsigned char> bad(static_cast<std::size_t>(rows), 0);
#pragma omp parallel for schedule(static)
  for (int r = 0; r < rows; ++r) {
    const FloatMask& m = pending[static_cast<std::size_t>(r / h)];
    const float* in = m.p.ptr<float>(r % h);
    unsigned char* out = fp.instances[m.instance].mask.ptr<unsigned char>(r % h);
    unsigned bad_row = 0;
    for (int x = 0; x < w; ++x) {  // selects, no branches: it vectorises
      const float v = in[x];
      const float lo = v > 0.0f ? v : 0.0f;  // NaN -> 0
      const float c = lo < 1.0f ? lo : 1.0f;
      bad_row |= static_cast<unsigned>(c != v);  // outside [0, 1] or NaN
      // Adding and removing 1.5 * 2^23 rounds to the nearest integer, ties to
      // even, in the default rounding mode: cvRound's and numpy.rint's rule.
      out[x] = static_cast<unsigned char>(static_cast<int>((c * 255.0f + kRoundMagic) - kRoundMagic));
    }
    bad[static_cast<std::size_t>(r)] = static_cast<unsigned char>(bad_row);
  }
  for (int r = 0; r < rows; ++r) {
    if (bad[static_cast<std::size_t>(r)]) {
      throw py::value_error(pending[static_cast<std::size_t>(r / h)].name + ": values must be finite and in [0, 1]");
    }
  }
}

}  // namespace instamap::python
