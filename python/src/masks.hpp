#pragma once
// Float32 soft masks from Python to the predictions format's 8-bit masks.
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "instamap/io/predictions.hpp"

namespace instamap::python {

/// A float32 mask waiting for its conversion to round(255 p), done without
/// the GIL (the caller's arrays stay referenced for the whole call).
struct FloatMask {
  cv::Mat p;         // view of the numpy array
  std::size_t instance;
  std::string name;
};

/// round(255 p) of every pending float mask into its instance's mask
/// (fp.instances[instance].mask, taken from `pool`, which keeps the buffers
/// from frame to frame so that they are not faulted in anew), rows of all masks
/// shared among the OpenMP threads, rounding as OpenCV's convertTo and
/// numpy's rint do (to nearest, ties to even). Call without the GIL. Throws
/// pybind11::value_error naming the first mask with a value outside [0, 1]
/// or not finite.
void convertMasks(const std::vector<FloatMask>& pending, io::FramePredictions& fp, std::vector<cv::Mat>& pool);

}  // namespace instamap::python
