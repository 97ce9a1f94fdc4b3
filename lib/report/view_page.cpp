#include "instamap/report/view_page.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>
#include <unordered_map>

#include "instamap/core/error.hpp"
#include "instamap/io/run_folder.hpp"
#include "instamap/io/surfel_ply.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "instamap/report/map_views.hpp"
#include "instamap/semantics/instance_export.hpp"
#include "instamap/util/atomic_file.hpp"
#include "instamap/util/base64.hpp"
#include "instamap/util/input_file.hpp"
#include "instamap/util/json.hpp"
#include "view_assets.hpp"

namespace instamap::report {
namespace fs = std::filesystem;
namespace {

constexpr const char* kGeneratorTag = "<meta name=\"generator\" content=\"instamap view\">";

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

std::optional<json::Value> optionalJson(const fs::path& file) {
  if (!fs::exists(file)) return std::nullopt;
  return json::parseFile(file);
}

std::optional<Trajectory> optionalTrajectory(const fs::path& file) {
  if (!fs::exists(file)) return std::nullopt;
  return io::readTrajectory(file);
}

/// frame_times.csv as named numeric columns.
json::Value readFrameTimes(const fs::path& file) {
  std::istringstream in(util::readInputFile(file));
  std::string line;
  if (!std::getline(in, line)) throw InputError(file, "empty file (expected a header line)");
  std::vector<std::string> names;
  {
    std::istringstream h(line);
    std::string n;
    while (std::getline(h, n, ',')) names.push_back(n);
  }
  if (names.empty()) throw InputError(file, "line 1: no column names");
  std::vector<std::vector<double>> cols(names.size());
  for (std::size_t ln = 2; std::getline(in, line); ++ln) {
    if (line.empty()) continue;
    std::size_t c = 0, start = 0;
    for (;; ++c) {
      const std::size_t end = std::min(line.find(',', start), line.size());
      if (c >= names.size()) throw InputError(file, "line " + std::to_string(ln) + ": more columns than the header");
      double v = 0;
      const auto r = std::from_chars(line.data() + start, line.data() + end, v);
      if (r.ec != std::errc() || r.ptr != line.data() + end || !std::isfinite(v)) {
        throw InputError(file, "line " + std::to_string(ln) + ": column '" + names[c] + "' is not a finite number");
      }
      cols[c].push_back(v);
      if (end == line.size()) break;
      start = end + 1;
    }
    if (c + 1 != names.size()) throw InputError(file, "line " + std::to_string(ln) + ": fewer columns than the header");
  }
  // A plot needs no more than a few thousand points.
  const std::size_t rows = cols.front().size(), stride = std::max<std::size_t>(1, (rows + 4999) / 5000);
  json::Value out;
  for (std::size_t c = 0; c < names.size(); ++c) {
    json::Array a;
    for (std::size_t i = 0; i < rows; i += stride) a.emplace_back(cols[c][i]);
    out.set(names[c], a);
  }
  return out;
}

double round4(double v) { return std::round(v * 1e4) / 1e4; }

json::Value trajectoryJson(const std::string& name, const Trajectory& t) {
  json::Array xyz;
  xyz.reserve(3 * t.size());
  for (const auto& p : t)
    for (int k = 0; k < 3; ++k) xyz.emplace_back(round4(p.pose.translation()[k]));
  json::Value j;
  j.set("name", name);
  j.set("positions", xyz);
  return j;
}

json::Array vec3(const Eigen::Vector3f& v) { return {double(v.x()), double(v.y()), double(v.z())}; }

std::string htmlEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

/// JSON that can sit inside a <script> element: no "</script>" can appear.
std::string scriptSafeJson(const json::Value& v) {
  const std::string s = v.dump(0);
  std::string o;
  o.reserve(s.size());
  for (char c : s) {
    if (c == '<') o += "\\u003c"; else o += c;
  }
  return o;
}

Intrinsics cameraOf(const json::Value* report, int& width, int& height) {
  Intrinsics K{525.0, 525.0, 319.5, 239.5};
  width = 640;
  height = 480;
  if (report == nullptr) return K;
  if (const json::Value* c = report->find("camera")) {
    K = {c->numberAt("fx"), c->numberAt("fy"), c->numberAt("cx"), c->numberAt("cy")};
    width = static_cast<int>(c->numberAt("width"));
    height = static_cast<int>(c->numberAt("height"));
  }
  return K;
}

std::vector<Pose> posesOf(const std::optional<Trajectory>& t) {
  std::vector<Pose> p;
  if (t)
    for (const auto& s : *t) p.push_back(s.pose);
  return p;
}

void appendBytes(std::vector<std::uint8_t>& buf, const void* data, std::size_t bytes) {
  const auto* b = static_cast<const std::uint8_t*>(data);
  buf.insert(buf.end(), b, b + bytes);
}

}  // namespace

std::vector<std::uint32_t> selectPoints(const std::vector<std::uint32_t>& group, std::size_t budget,
                                        std::size_t min_per_group) {
  std::uint32_t groups = 0;
  for (const auto g : group) groups = std::max(groups, g + 1);
  std::vector<std::size_t> count(groups, 0);
  for (const auto g : group) ++count[g];
  const std::size_t n = group.size();
  std::vector<double> keep(groups, 1.0);  // probability of keeping a point of the group
  if (n > budget) {
    for (std::uint32_t g = 0; g < groups; ++g) {
      if (count[g] == 0) continue;
      const double share = static_cast<double>(budget) * static_cast<double>(count[g]) / static_cast<double>(n);
      const double quota = std::max(share, static_cast<double>(std::min(count[g], min_per_group)));
      keep[g] = std::min(1.0, quota / static_cast<double>(count[g]));
    }
  }
  std::vector<std::vector<std::uint32_t>> by_group(groups);
  for (std::size_t i = 0; i < n; ++i) {
    const auto g = group[i];
    const double u = static_cast<double>(splitmix(i) >> 11) * 0x1.0p-53;
    if (keep[g] >= 1.0 || u < keep[g]) by_group[g].push_back(static_cast<std::uint32_t>(i));
  }
  std::vector<std::uint32_t> out;
  for (const auto& v : by_group) out.insert(out.end(), v.begin(), v.end());
  return out;
}

json::Value cameraJson(const Intrinsics& K, int width, int height) {
  json::Value c;
  c.set("fx", K.fx);
  c.set("fy", K.fy);
  c.set("cx", K.cx);
  c.set("cy", K.cy);
  c.set("width", width);
  c.set("height", height);
  return c;
}

bool isViewPage(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::string head(4096, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  return head.find(kGeneratorTag) != std::string::npos;
}

ViewPageSummary writeViewPage(const fs::path& run_dir, const fs::path& out, const ViewPageConfig& config) {
  if (!fs::is_directory(run_dir)) {
    throw InputError(run_dir, fs::exists(run_dir) ? "is a file, not a run folder" : "run folder not found");
  }
  if (config.max_points < 1) throw InputError(out, "the point budget must be at least 1");
  if (config.require_finished && io::outputState(run_dir, "run") == "running") {
    throw InputError(run_dir, "the run did not finish (its marker still says running): there is no map to show");
  }
  if (fs::exists(out) && (fs::is_directory(out) || !isViewPage(out))) {
    throw InputError(out, "exists and is not a page instamap wrote; refusing to overwrite it");
  }
  const auto report = optionalJson(run_dir / "report.json");
  const auto instances = optionalJson(run_dir / "instances.json");
  const auto online = optionalTrajectory(run_dir / "trajectory.txt");
  const auto final_traj = optionalTrajectory(run_dir / "trajectory_final.txt");
  const io::SurfelCloud cloud = io::readSurfelPly(run_dir / "map.ply");

  // Instances: index k + 1 in the page for the k-th listed instance; any
  // other id (not output) shows as background.
  json::Array inst_meta;
  std::unordered_map<std::int32_t, std::uint32_t> index_of;
  json::Array classes;
  if (instances) {
    try {
      if (const json::Value* c = instances->find("classes")) classes = c->asArray();
      for (const json::Value& v : instances->arrayAt("instances")) {
        const int id = static_cast<int>(v.numberAt("id"));
        const std::vector<double> probs = v.numbersAt("class_probs");
        json::Value e;
        e.set("id", id);
        e.set("class", v.stringAt("class"));
        const auto top = std::max_element(probs.begin(), probs.end());
        e.set("class_index", top == probs.end() ? 0 : static_cast<int>(top - probs.begin()));
        e.set("top_prob", top == probs.end() ? 0.0 : *top);
        e.set("surfels", v.numberAt("surfels"));
        e.set("observations", v.numberAt("observations"));
        e.set("bbox_min", v.at("bbox_min"));
        e.set("bbox_max", v.at("bbox_max"));
        const auto rgb = semantics::instanceColourRgb8(id);
        e.set("colour", json::Array{int(rgb[0]), int(rgb[1]), int(rgb[2])});
        index_of[id] = static_cast<std::uint32_t>(inst_meta.size() + 1);
        inst_meta.push_back(e);
      }
    } catch (const std::runtime_error& e) {
      throw InputError(run_dir / "instances.json", e.what());
    }
  }

  const std::size_t n_all = cloud.size();
  std::vector<std::uint32_t> group(n_all, 0);
  for (std::size_t i = 0; i < n_all && !cloud.instance.empty(); ++i) {
    const auto it = index_of.find(cloud.instance[i]);
    if (it != index_of.end()) group[i] = it->second;
  }
  const std::vector<std::uint32_t> keep = selectPoints(group, config.max_points, config.min_points_per_instance);
  const std::size_t n = keep.size();
  std::size_t background = 0;
  while (background < n && group[keep[background]] == 0) ++background;

  // Binary block: confidence f32, page instance u32, position u16 x3 (over the
  // box), colour u8 x3, p_o u8; little-endian, each block 4-byte aligned.
  Eigen::Vector3f lo = Eigen::Vector3f::Zero(), hi = Eigen::Vector3f::Zero();
  if (n_all > 0) {
    lo = hi = cloud.position.front();
    for (const auto& p : cloud.position) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  const Eigen::Vector3f span = (hi - lo).cwiseMax(Eigen::Vector3f::Constant(1e-6f));
  std::vector<std::uint8_t> bin;
  bin.reserve(18 * n + 4);
  for (const auto i : keep) {
    const float c = cloud.confidence.empty() ? 0.0f : cloud.confidence[i];
    appendBytes(bin, &c, 4);
  }
  for (const auto i : keep) appendBytes(bin, &group[i], 4);
  for (const auto i : keep) {
    for (int k = 0; k < 3; ++k) {
      const float q = (cloud.position[i][k] - lo[k]) / span[k] * 65535.0f + 0.5f;
      const auto v = static_cast<std::uint16_t>(std::clamp(q, 0.0f, 65535.0f));
      appendBytes(bin, &v, 2);
    }
  }
  for (const auto i : keep) appendBytes(bin, cloud.colour[i].data(), 3);
  for (const auto i : keep) {
    const float p = cloud.p_o.empty() ? 0.0f : cloud.p_o[i];
    const auto v = static_cast<std::uint8_t>(std::clamp(p, 0.0f, 1.0f) * 255.0f + 0.5f);
    bin.push_back(v);
  }

  int width = 640, height = 480;
  const Intrinsics K = cameraOf(report ? &*report : nullptr, width, height);
  const ViewPoint view = overviewViewPoint(cloud.position, posesOf(online), K, width, height);

  json::Value meta;
  meta.set("title", config.title.empty() ? fs::absolute(run_dir).lexically_normal().filename().string() : config.title);
  meta.set("folder", fs::absolute(run_dir).lexically_normal().string());
  json::Value pts;
  pts.set("count", n);
  pts.set("in_map", n_all);
  pts.set("background", background);
  pts.set("box_min", vec3(lo));
  pts.set("box_max", vec3(hi));
  pts.set("has_confidence", !cloud.confidence.empty());
  pts.set("has_p_o", !cloud.p_o.empty());
  pts.set("has_instances", !cloud.instance.empty());
  meta.set("points", pts);
  meta.set("semantic", instances.has_value());
  meta.set("classes", classes);
  meta.set("instances", inst_meta);
  json::Value v;
  v.set("eye", vec3(view.eye));
  v.set("target", vec3(view.target));
  v.set("up", vec3(view.up));
  v.set("radius", 0.5 * static_cast<double>((view.box_max - view.box_min).norm()));
  v.set("fov_y_deg", 2.0 * std::atan(0.5 * height / K.fy) * 180.0 / 3.14159265358979);
  meta.set("view", v);
  json::Array trajectories;
  if (online) trajectories.push_back(trajectoryJson("online", *online));
  if (final_traj) trajectories.push_back(trajectoryJson("final", *final_traj));
  meta.set("trajectories", trajectories);
  const Trajectory* last = final_traj ? &*final_traj : online ? &*online : nullptr;
  if (last != nullptr && !last->empty()) {
    json::Value f = cameraJson(K, width, height);
    const Pose& p = last->back().pose;
    json::Array r;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) r.emplace_back(p.linear()(a, b));
    f.set("rotation", r);
    f.set("position", json::Array{p.translation().x(), p.translation().y(), p.translation().z()});
    meta.set("frustum", f);
  }
  if (report) {
    json::Value r;
    for (const auto& [key, value] : report->asObject())
      if (key != "config") r.set(key, value);
    if (const json::Value* c = report->find("config")) {
      if (const json::Value* m = c->find("map")) {
        if (const json::Value* s = m->find("stable_confidence")) meta.set("stable_confidence", *s);
      }
    }
    meta.set("report", r);
  }
  if (fs::exists(run_dir / "frame_times.csv")) meta.set("frame_times", readFrameTimes(run_dir / "frame_times.csv"));
  json::Value images;
  for (const char* name : {"map_rgb.png", "map_instances.png"}) {
    if (fs::exists(run_dir / name)) {
      images.set(name, "data:image/png;base64," + util::base64(util::readInputFile(run_dir / name)));
    }
  }
  meta.set("images", images);

  // The page: the template with its parts filled in.
  std::string page;
  page.reserve(bin.size() * 4 / 3 + 1200000);
  const std::string tmpl = detail::embeddedAsset("view.html");
  const std::pair<std::string, std::string> parts[] = {
      {"{{GENERATOR}}", kGeneratorTag},
      {"{{TITLE}}", htmlEscape(meta.stringAt("title"))},
      {"{{CSS}}", detail::embeddedAsset("view.css")},
      {"{{META}}", scriptSafeJson(meta)},
      {"{{POINTS}}", ""},
      {"{{THREE}}", detail::embeddedAsset("three.min.js")},
      {"{{CONTROLS}}", detail::embeddedAsset("OrbitControls.js")},
      {"{{VIEWJS}}", detail::embeddedAsset("view.js")},
  };
  std::size_t pos = 0;
  while (pos < tmpl.size()) {
    const std::size_t open = tmpl.find("{{", pos);
    if (open == std::string::npos) {
      page.append(tmpl, pos, std::string::npos);
      break;
    }
    page.append(tmpl, pos, open - pos);
    const std::size_t close = tmpl.find("}}", open);
    const std::string key = tmpl.substr(open, close + 2 - open);
    bool found = false;
    for (const auto& [k, value] : parts) {
      if (k != key) continue;
      found = true;
      if (k == "{{POINTS}}") {
        util::appendBase64(page, bin.data(), bin.size());
      } else {
        page += value;
      }
    }
    if (!found) page += key;
    pos = close + 2;
  }
  util::writeFileAtomically(out, page);
  ViewPageSummary s;
  s.points_in_map = n_all;
  s.points_shown = n;
  s.instances = inst_meta.size();
  s.bytes = page.size();
  return s;
}

}  // namespace instamap::report
