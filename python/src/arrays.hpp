#pragma once
// numpy <-> cv::Mat at the module's boundary: argument checks that name the
// argument, and arrays that share memory with the object that owns it.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

namespace instamap::python {

namespace py = pybind11;

/// Checks that `a` is a numpy array of dtype T, C-contiguous, with `ndim`
/// dimensions; dims >= 0 must match. TypeError for a non-array or the wrong
/// dtype, ValueError for the wrong shape or a non-contiguous layout; both
/// name `what`.
template <typename T>
py::array checkedArray(const py::handle& obj, const char* what, std::vector<py::ssize_t> dims) {
  if (!py::isinstance<py::array>(obj)) {
    throw py::type_error(std::string(what) + ": expected a numpy array, got " +
                         std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  py::array a = py::reinterpret_borrow<py::array>(obj);
  if (!a.dtype().is(py::dtype::of<T>())) {
    throw py::type_error(std::string(what) + ": expected dtype " + std::string(py::str(py::dtype::of<T>())) +
                         ", got " + std::string(py::str(a.dtype())));
  }
  auto shape_text = [&] {
    std::string s = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
    return s + (a.ndim() == 1 ? ",)" : ")");
  };
  if (a.ndim() != static_cast<py::ssize_t>(dims.size())) {
    throw py::value_error(std::string(what) + ": expected " + std::to_string(dims.size()) + " dimensions, got shape " +
                          shape_text());
  }
  for (std::size_t i = 0; i < dims.size(); ++i) {
    if (dims[i] >= 0 && a.shape(static_cast<py::ssize_t>(i)) != dims[i]) {
      throw py::value_error(std::string(what) + ": shape " + shape_text() + " does not match the expected size " +
                            std::to_string(dims[i]) + " in dimension " + std::to_string(i));
    }
  }
  if (!(a.flags() & py::array::c_style)) {
    throw py::value_error(std::string(what) + ": array is not C-contiguous (use numpy.ascontiguousarray)");
  }
  return a;
}

/// A cv::Mat header over a checked array's memory (no copy; valid while `a` lives).
inline cv::Mat matView(const py::array& a, int type) {
  const int rows = static_cast<int>(a.shape(0)), cols = static_cast<int>(a.shape(1));
  return cv::Mat(rows, cols, type, const_cast<void*>(a.data()));
}

/// A numpy array over `mat`'s pixels; the array holds a reference to the
/// Mat's buffer (cv::Mat reference counting), so no copy is made.
inline py::array arrayOfMat(const cv::Mat& mat) {
  auto keep = std::make_unique<cv::Mat>(mat);  // owned by the capsule from here on
  py::capsule owner(keep.get(), [](void* p) { std::default_delete<cv::Mat>()(static_cast<cv::Mat*>(p)); });
  keep.release();
  std::vector<py::ssize_t> shape = {mat.rows, mat.cols};
  if (mat.channels() > 1) shape.push_back(mat.channels());
  py::dtype dt = mat.depth() == CV_8U ? py::dtype::of<std::uint8_t>()
                 : mat.depth() == CV_16U ? py::dtype::of<std::uint16_t>()
                 : mat.depth() == CV_32F ? py::dtype::of<float>()
                                         : py::dtype::of<double>();
  std::vector<py::ssize_t> strides = {static_cast<py::ssize_t>(mat.step[0]), static_cast<py::ssize_t>(mat.elemSize())};
  if (mat.channels() > 1) strides.push_back(static_cast<py::ssize_t>(mat.elemSize1()));
  return py::array(dt, shape, strides, mat.data, owner);
}

}  // namespace instamap::python
