#include "instamap/eval/eval_json.hpp"

namespace instamap::eval {

json::Value ateToJson(const AteResult& r, const std::string& ground_truth, const std::string& estimate) {
  json::Value j;
  if (!ground_truth.empty()) j.set("ground_truth", ground_truth);
  if (!estimate.empty()) j.set("estimate", estimate);
  j.set("pairs", r.pairs);
  j.set("rmse_m", r.rmse);
  j.set("mean_m", r.mean);
  j.set("median_m", r.median);
  j.set("max_m", r.max);
  j.set("min_m", r.min);
  json::Array T;
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 4; ++k) T.emplace_back(r.alignment.matrix()(i, k));
  j.set("alignment_row_major", T);
  return j;
}

json::Value rpeToJson(const RpeResult& r, const RpeOptions& options) {
  json::Value j;
  j.set("pairs", r.pairs);
  j.set("delta", options.delta);
  j.set("delta_unit", options.unit == DeltaUnit::Seconds ? "s" : "frames");
  j.set("trans_rmse_m", r.trans_rmse);
  j.set("trans_mean_m", r.trans_mean);
  j.set("trans_median_m", r.trans_median);
  j.set("trans_max_m", r.trans_max);
  j.set("rot_rmse_deg", r.rot_rmse_deg);
  j.set("rot_mean_deg", r.rot_mean_deg);
  j.set("rot_median_deg", r.rot_median_deg);
  j.set("rot_max_deg", r.rot_max_deg);
  return j;
}

json::Value iouToJson(const IouResult& r) {
  json::Value j;
  j.set("single_frame_iou", r.single_frame);
  j.set("map_iou", r.map);
  j.set("pairs", r.pairs);
  j.set("frames", r.frames);
  json::Array objs;
  for (const auto& ob : r.objects) {
    json::Value e;
    e.set("gt_id", ob.gt_id);
    e.set("class", ob.gt_class);
    e.set("map_id", ob.map_id);
    e.set("frames", ob.frames);
    e.set("single_frame_iou", ob.single_frame);
    e.set("map_iou", ob.map);
    e.set("map_precision", ob.map_precision);
    e.set("map_recall", ob.map_recall);
    e.set("map_instances", ob.map_instances);
    e.set("area_fraction", ob.area_fraction);
    objs.push_back(e);
  }
  j.set("objects", objs);
  return j;
}

json::Value reconToJson(const ReconResult& r) {
  json::Value j;
  j.set("mean_mm", r.mean_mm);
  json::Array objs;
  for (const auto& ob : r.objects) {
    json::Value e;
    e.set("id", ob.id);
    e.set("class", ob.class_name);
    e.set("model", ob.model);
    e.set("points", ob.points);
    e.set("aligned_mm", ob.mean_before_icp_mm);
    e.set("mean_mm", ob.mean_mm);
    objs.push_back(e);
  }
  j.set("objects", objs);
  json::Array un;
  for (int id : r.unmatched) un.emplace_back(id);
  j.set("unmatched", un);
  return j;
}

}  // namespace instamap::eval
