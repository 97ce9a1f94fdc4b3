#pragma once
// The parts of the _instamap extension module, bound in module.cpp.
#include <string>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "instamap/core/pose.hpp"

#include "instamap/pipeline/config.hpp"

namespace instamap::python {

namespace py = pybind11;

void bindSequence(py::module_& m);
void bindMapper(py::module_& m);
void bindEval(py::module_& m);

/// A trajectory as an (N, 8) float64 array of rows t tx ty tz qx qy qz qw.
py::array trajectoryArray(const Trajectory& t);

/// Defaults, then a config file and/or a JSON text (as a Python dict
/// becomes), each checked as `--config` checks a file.
pipeline::MapperConfig makeConfig(const std::string& json_text, const std::string& file);

}  // namespace instamap::python
