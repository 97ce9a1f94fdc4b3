// instamap.Camera and instamap.Sequence: TUM-layout sequences as numpy frames.
#include <opencv2/imgproc.hpp>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "arrays.hpp"
#include "bindings.hpp"
#include "instamap/core/error.hpp"
#include "instamap/io/sequence.hpp"
#include "instamap/io/trajectory_io.hpp"

namespace instamap::python {

py::array trajectoryArray(const Trajectory& t) {
  py::array_t<double> a({static_cast<py::ssize_t>(t.size()), py::ssize_t{8}});
  auto o = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < t.size(); ++i) {
    const Eigen::Quaterniond q(t[i].pose.rotation());
    const Eigen::Vector3d p = t[i].pose.translation();
    const double row[8] = {t[i].timestamp, p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
    for (int k = 0; k < 8; ++k) o(static_cast<py::ssize_t>(i), k) = row[k];
  }
  return std::move(a);
}

namespace {

/// One loaded frame: images as numpy arrays sharing the decoded buffers.
struct PyFrame {
  std::size_t index = 0;
  double timestamp = 0;
  std::string stamp_text, stem, rgb_path, depth_path;
  py::array rgb, depth;
};

/// The library's frame (BGR) as a Python frame (RGB); call without the GIL
/// for the conversion, with it for the arrays (toPyFrame).
void toRgb(io::Frame& f) {
  cv::Mat rgb;
  cv::cvtColor(f.rgb, rgb, cv::COLOR_BGR2RGB);  // numpy users expect RGB
  f.rgb = rgb;
}

PyFrame toPyFrame(const io::Frame& f) {
  PyFrame p;
  p.index = f.index;
  p.timestamp = f.info.timestamp;
  p.stamp_text = f.info.stamp_text;
  p.stem = f.info.stem;
  p.rgb_path = f.info.rgb.string();
  p.depth_path = f.info.depth.string();
  p.rgb = arrayOfMat(f.rgb);
  p.depth = arrayOfMat(f.depth);
  return p;
}

PyFrame loadFrame(const io::Sequence& seq, py::ssize_t i) {
  const auto n = static_cast<py::ssize_t>(seq.size());
  if (i < 0) i += n;
  if (i < 0 || i >= n) throw py::index_error("frame index out of range (" + std::to_string(n) + " frames)");
  io::Frame f;
  {
    py::gil_scoped_release unlocked;
    f = seq.load(static_cast<std::size_t>(i));
    toRgb(f);
  }
  return toPyFrame(f);
}

/// Frames decoded ahead by the library's reader thread (io::FrameStream),
/// as `instamap run` reads them: decoding overlaps the caller's work.
struct PyFrameStream {
  std::unique_ptr<io::FrameStream> stream;
};

}  // namespace

void bindSequence(py::module_& m) {
  py::class_<CameraModel>(m, "Camera", "Pinhole intrinsics (pixels) and the depth image's units per metre.")
      .def(py::init([](double fx, double fy, double cx, double cy, double depth_scale) {
             if (!(std::isfinite(fx) && std::isfinite(fy) && std::isfinite(cx) && std::isfinite(cy) && fx > 0 && fy > 0)) {
               throw py::value_error("Camera: fx and fy must be positive and fx, fy, cx, cy finite");
             }
             if (!(std::isfinite(depth_scale) && depth_scale > 0)) throw py::value_error("Camera: depth_scale must be positive");
             CameraModel c;
             c.K = {fx, fy, cx, cy};
             c.depth_units_per_metre = depth_scale;
             c.source = "Python";
             return c;
           }),
           py::arg("fx"), py::arg("fy"), py::arg("cx"), py::arg("cy"), py::arg("depth_scale") = 5000.0)
      .def_property_readonly("fx", [](const CameraModel& c) { return c.K.fx; })
      .def_property_readonly("fy", [](const CameraModel& c) { return c.K.fy; })
      .def_property_readonly("cx", [](const CameraModel& c) { return c.K.cx; })
      .def_property_readonly("cy", [](const CameraModel& c) { return c.K.cy; })
      .def_property_readonly("depth_scale", [](const CameraModel& c) { return c.depth_units_per_metre; },
                             "depth units per metre")
      .def_readonly("source", &CameraModel::source)
      .def("__repr__", [](const CameraModel& c) {
        return "Camera(fx=" + std::to_string(c.K.fx) + ", fy=" + std::to_string(c.K.fy) + ", cx=" +
               std::to_string(c.K.cx) + ", cy=" + std::to_string(c.K.cy) +
               ", depth_scale=" + std::to_string(c.depth_units_per_metre) + ")";
      });

  py::class_<PyFrame>(m, "Frame", "One RGB-D frame: rgb uint8 HxWx3 (RGB order), depth uint16 HxW (sensor units).")
      .def_readonly("index", &PyFrame::index)
      .def_readonly("timestamp", &PyFrame::timestamp)
      .def_readonly("stamp_text", &PyFrame::stamp_text, "the timestamp as the list wrote it")
      .def_readonly("stem", &PyFrame::stem, "rgb file name without extension")
      .def_readonly("rgb_path", &PyFrame::rgb_path)
      .def_readonly("depth_path", &PyFrame::depth_path)
      .def_readonly("rgb", &PyFrame::rgb)
      .def_readonly("depth", &PyFrame::depth);

  py::class_<PyFrameStream>(m, "_FrameStream")
      .def("__iter__", [](py::object self) { return self; })
      .def("__next__", [](PyFrameStream& st) {
        std::optional<io::Frame> f;
        {
          py::gil_scoped_release unlocked;
          f = st.stream->next();  // rethrows what the reader hit (InputError naming the file)
          if (f) toRgb(*f);
        }
        if (!f) throw py::stop_iteration();
        return toPyFrame(*f);
      });

  py::class_<io::Sequence>(m, "_Sequence")
      .def(py::init([](const std::filesystem::path& dir, std::optional<std::vector<double>> intrinsics,
                       std::optional<double> depth_scale) {
             io::SequenceOptions o;
             if (intrinsics) {
               if (intrinsics->size() != 4) throw py::value_error("intrinsics: expected (fx, fy, cx, cy)");
               o.camera.intrinsics = Intrinsics{(*intrinsics)[0], (*intrinsics)[1], (*intrinsics)[2], (*intrinsics)[3]};
             }
             if (depth_scale) {
               if (!(std::isfinite(*depth_scale) && *depth_scale > 0)) throw py::value_error("depth_scale: must be positive");
               o.camera.depth_units_per_metre = *depth_scale;
             }
             return io::Sequence::open(dir, o);
           }),
           py::arg("path"), py::arg("intrinsics") = py::none(), py::arg("depth_scale") = py::none())
      .def("__len__", &io::Sequence::size)
      .def("__getitem__", &loadFrame)
      .def("stream", [](const io::Sequence& seq, std::size_t first, std::optional<std::size_t> count,
                        std::size_t read_ahead) {
             if (read_ahead < 1) throw py::value_error("read_ahead: must be at least 1");
             PyFrameStream st;
             st.stream = std::make_unique<io::FrameStream>(seq, first, count.value_or(seq.size()), read_ahead);
             return st;
           },
           py::arg("first") = 0, py::arg("count") = py::none(), py::arg("read_ahead") = 4,
           py::keep_alive<0, 1>())  // the stream reads through the sequence
      .def_property_readonly("path", [](const io::Sequence& s) { return s.dir().string(); })
      .def_property_readonly("camera", &io::Sequence::camera)
      .def_property_readonly("list_source", &io::Sequence::listSource)
      .def_property_readonly("timestamps", [](const io::Sequence& s) {
        py::array_t<double> a(static_cast<py::ssize_t>(s.size()));
        for (std::size_t i = 0; i < s.size(); ++i) a.mutable_at(static_cast<py::ssize_t>(i)) = s.info(i).timestamp;
        return a;
      })
      .def_property_readonly("stems", [](const io::Sequence& s) {
        std::vector<std::string> v;
        for (std::size_t i = 0; i < s.size(); ++i) v.push_back(s.info(i).stem);
        return v;
      })
      .def_property_readonly("ground_truth", [](const io::Sequence& s) -> py::object {
        const auto file = s.dir() / "groundtruth.txt";
        if (!std::filesystem::exists(file)) return py::none();
        return trajectoryArray(io::readTrajectory(file));
      }, "groundtruth.txt as an (N, 8) array t tx ty tz qx qy qz qw, or None");

  m.def("read_trajectory", [](const std::filesystem::path& file) { return trajectoryArray(io::readTrajectory(file)); },
        py::arg("path"), "A TUM trajectory file as an (N, 8) array t tx ty tz qx qy qz qw.");
}

}  // namespace instamap::python
