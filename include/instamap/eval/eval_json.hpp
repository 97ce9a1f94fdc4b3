#pragma once
/// Evaluation results as JSON: what `instamap eval ... --json` writes and the
/// Python API's instamap.eval functions return (one definition of the fields).
#include <string>

#include "instamap/eval/reconstruction_error.hpp"
#include "instamap/eval/segmentation_iou.hpp"
#include "instamap/eval/trajectory_metrics.hpp"
#include "instamap/util/json.hpp"

namespace instamap::eval {

/// pairs, rmse_m, mean_m, median_m, max_m, min_m, alignment_row_major (and the inputs' names when given).
json::Value ateToJson(const AteResult& r, const std::string& ground_truth = {}, const std::string& estimate = {});
/// pairs, delta, delta_unit ("s" or "frames"), trans_*_m, rot_*_deg.
json::Value rpeToJson(const RpeResult& r, const RpeOptions& options);
/// single_frame_iou, map_iou, pairs, frames, objects[...].
json::Value iouToJson(const IouResult& r);
/// mean_mm, objects[...], unmatched.
json::Value reconToJson(const ReconResult& r);

}  // namespace instamap::eval
