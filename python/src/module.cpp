// The _instamap extension module: bindings of the library for the pure-Python
// package `instamap` (python/instamap), which is the documented API.
#include <omp.h>

#include "bindings.hpp"
#include "instamap/core/error.hpp"
#include "instamap/util/json.hpp"

namespace instamap::python {

pipeline::MapperConfig makeConfig(const std::string& json_text, const std::string& file) {
  pipeline::MapperConfig cfg;
  if (!file.empty()) pipeline::loadConfigFile(cfg, file);
  if (!json_text.empty()) {
    json::Value doc;
    try {
      doc = json::parse(json_text);
    } catch (const std::exception& e) {
      throw InputError(std::string("config: ") + e.what());
    }
    pipeline::applyConfigJson(cfg, doc, "config");
  }
  pipeline::validateConfig(cfg, file.empty() ? "config" : file);
  return cfg;
}

}  // namespace instamap::python

PYBIND11_MODULE(_instamap, m) {
  namespace py = pybind11;
  using namespace instamap::python;
  m.doc() = "instamap's C++ core; use the package `instamap`.";
  // InputError: bad input data or parameters, one line naming the file or
  // the parameter, exactly as the CLI prints it after "error: ".
  // (std::invalid_argument becomes ValueError through pybind11's own translation.)
  py::register_exception<instamap::InputError>(m, "InputError", PyExc_ValueError);
  bindSequence(m);
  bindMapper(m);
  bindEval(m);
  m.def("default_config_json", [] { return instamap::pipeline::configToJson({}).dump(-1); });
  m.def("check_config_json", [](const std::string& text, const std::string& file) {
    return instamap::pipeline::configToJson(makeConfig(text, file)).dump(-1);
  }, py::arg("json_text"), py::arg("file") = "");
  m.def("set_num_threads", [](int n) {
    if (n < 1) throw py::value_error("set_num_threads: n must be at least 1");
    omp_set_num_threads(n);
  }, py::arg("n"), "OpenMP threads the mapper uses (default: all cores, or OMP_NUM_THREADS).");
  m.def("get_num_threads", [] { return omp_get_max_threads(); });
  m.def("describe_config", [] { return instamap::pipeline::describeConfig({}); });
}
