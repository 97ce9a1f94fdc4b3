#include "instamap/pipeline/run_output.hpp"

#include "instamap/core/error.hpp"
#include "instamap/io/image_file.hpp"
#include "instamap/io/surfel_ply.hpp"
#include "instamap/semantics/instance_export.hpp"
#include "instamap/util/json.hpp"

namespace instamap::pipeline {
namespace {

void makeDir(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir, "cannot create folder: " + ec.message());
}

/// instances.json, objects/<id>_<class>.ply and map_instances.ply; the ids written.
std::vector<int> writeInstanceOutputs(const std::filesystem::path& out, const Mapper& mapper) {
  const auto& m = mapper.map();
  const auto summaries = semantics::summarizeInstances(m, mapper.instances(), mapper.config().semantics.min_observations);
  std::vector<int> ids;
  for (const auto& s : summaries) ids.push_back(s.id);
  const semantics::OutputInstances shown(ids);
  json::writeFile(out / "instances.json", semantics::instancesToJson(summaries, mapper.instances().classes()));
  makeDir(out / "objects");
  for (const auto& s : summaries) {
    io::writeSurfelPly(out / "objects" / semantics::objectFileName(s), m,
                       [&](std::size_t i) { return m.objectInstance(i) == s.id; });
  }
  io::writeSurfelPly(out / "map_instances.ply", m, {},
                     [&](std::size_t i) { return semantics::instanceColour(shown(m.objectInstance(i))); });
  return ids;
}

}  // namespace

RunOutputSummary writeRunOutputs(const std::filesystem::path& dir, const Mapper& mapper, const RunReport& report,
                                 const std::vector<RunFrame>& frames, const RunOutputOptions& options) {
  RunOutputSummary summary;
  summary.surfels_written = io::writeSurfelPly(dir / "map.ply", mapper.map());
  json::Value rep = report.toJson(mapper, options.interrupted);
  if (!options.sequence.empty()) rep.set("sequence", options.sequence);
  if (options.semantic) {
    const std::vector<int> ids = writeInstanceOutputs(dir, mapper);
    summary.objects = ids.size();
    if (options.masks) {
      makeDir(dir / "masks");
      const semantics::OutputInstances output(ids);
      for (const auto& f : frames) {
        const cv::Mat mask =
            semantics::renderInstanceMask(mapper.renderer(), mapper.map(), f.pose, mapper.frames(), output);
        io::writeImage(dir / "masks" / (f.stem + ".png"), mask);
      }
    }
    rep.set("semantics", report.semanticsJson(mapper, options.skipped_detection_frames));
  }
  report.writeFrameTimes(dir / "frame_times.csv");
  json::writeFile(dir / "report.json", rep);
  return summary;
}

}  // namespace instamap::pipeline
