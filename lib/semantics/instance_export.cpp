#include "instamap/semantics/instance_export.hpp"

#include <algorithm>

namespace instamap::semantics {

std::vector<InstanceSummary> summarizeInstances(const map::SurfelMap& map, const InstanceTable& table,
                                                int min_observations) {
  std::vector<InstanceSummary> out(table.size());
  for (std::size_t i = 0; i < map.slots(); ++i) {
    if (!map.alive[i] || !map.isStable(i)) continue;  // the confirmed map only
    const int id = map.objectInstance(i);
    if (id <= 0 || static_cast<std::size_t>(id) > out.size()) continue;
    InstanceSummary& s = out[static_cast<std::size_t>(id - 1)];
    if (s.surfels == 0) s.box_min = s.box_max = map.position[i];
    s.box_min = s.box_min.cwiseMin(map.position[i]);
    s.box_max = s.box_max.cwiseMax(map.position[i]);
    ++s.surfels;
  }
  std::vector<InstanceSummary> kept;
  for (const InstanceRecord& r : table.records()) {
    InstanceSummary s = out[static_cast<std::size_t>(r.id - 1)];
    if (s.surfels == 0 || r.observations < min_observations) continue;
    s.id = r.id;
    s.class_index = table.argmaxClass(r.id);
    s.class_name = table.classes().at(static_cast<std::size_t>(s.class_index));
    s.class_probs = r.class_probs;
    s.observations = r.observations;
    kept.push_back(std::move(s));
  }
  return kept;
}

json::Value instancesToJson(const std::vector<InstanceSummary>& summaries, const std::vector<std::string>& classes) {
  json::Value doc;
  json::Array cls;
  for (const auto& c : classes) cls.emplace_back(c);
  doc.set("classes", cls);
  json::Array list;
  for (const auto& s : summaries) {
    json::Value e;
    e.set("id", s.id);
    e.set("class", s.class_name);
    json::Array probs;
    for (float p : s.class_probs) probs.emplace_back(static_cast<double>(p));
    e.set("class_probs", probs);
    e.set("observations", s.observations);
    e.set("surfels", s.surfels);
    auto vec = [](const Eigen::Vector3f& v) {
      return json::Value(json::Array{static_cast<double>(v.x()), static_cast<double>(v.y()), static_cast<double>(v.z())});
    };
    e.set("bbox_min", vec(s.box_min));
    e.set("bbox_max", vec(s.box_max));
    e.set("file", "objects/" + objectFileName(s));
    list.push_back(e);
  }
  doc.set("instances", list);
  return doc;
}

Eigen::Vector3f instanceColour(int id) {
  if (id <= 0) return {128, 128, 128};
  // Golden-angle hues at full saturation: neighbouring ids look different.
  const float h = std::fmod(static_cast<float>(id) * 137.508f, 360.0f) / 60.0f;
  const float x = 1.0f - std::abs(std::fmod(h, 2.0f) - 1.0f);
  Eigen::Vector3f c;
  switch (static_cast<int>(h)) {
    case 0: c = {1, x, 0}; break;
    case 1: c = {x, 1, 0}; break;
    case 2: c = {0, 1, x}; break;
    case 3: c = {0, x, 1}; break;
    case 4: c = {x, 0, 1}; break;
    default: c = {1, 0, x}; break;
  }
  return 40.0f + 215.0f * c.array();
}

std::array<std::uint8_t, 3> instanceColourRgb8(int id) {
  const Eigen::Vector3f c = instanceColour(id);
  std::array<std::uint8_t, 3> b{};
  for (int k = 0; k < 3; ++k) b[static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(std::clamp(c[k], 0.0f, 255.0f) + 0.5f);
  return b;
}

std::string objectFileName(const InstanceSummary& s) {
  std::string name = s.class_name;
  for (char& ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '-' && ch != '_') ch = '_';
  return std::to_string(s.id) + "_" + name + ".ply";
}

OutputInstances::OutputInstances(const std::vector<int>& ids) {
  for (int id : ids) {
    if (id <= 0) continue;
    if (kept_.size() <= static_cast<std::size_t>(id)) kept_.resize(static_cast<std::size_t>(id) + 1, 0);
    kept_[static_cast<std::size_t>(id)] = 1;
  }
}

cv::Mat renderInstanceMask(const map::SplatRenderer& renderer, const map::SurfelMap& map, const Pose& pose, int now,
                           const OutputInstances& output, const DepthEdges* edges, const MaskDepthGateConfig& gate,
                           std::size_t* relabelled) {
  const map::RenderedModel m = renderer.render(map, pose, map::SurfelFilter::Stable, now, false);
  cv::Mat out(m.instance.size(), CV_16UC1);
  for (int v = 0; v < out.rows; ++v) {
    const int* in = m.instance.ptr<int>(v);
    std::uint16_t* o = out.ptr<std::uint16_t>(v);
    for (int u = 0; u < out.cols; ++u) {
      const int id = output(in[u]);
      o[u] = id <= 65535 ? static_cast<std::uint16_t>(id) : 0;
    }
  }
  if (edges != nullptr && gate.enabled) {
    const std::size_t n = gateMaskByDepth(out, m.levels[0].depth, *edges, gate);
    if (relabelled != nullptr) *relabelled += n;
  }
  return out;
}

}  // namespace instamap::semantics
