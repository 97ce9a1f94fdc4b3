#include "instamap/eval/reconstruction_error.hpp"

#include <algorithm>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include <pcl/console/print.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>

#include "instamap/core/error.hpp"
#include "instamap/eval/trajectory_metrics.hpp"
#include "instamap/io/ply.hpp"
#include "instamap/io/surfel_ply.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "instamap/util/json.hpp"

namespace fs = std::filesystem;

namespace instamap::eval {

float pointTriangleDistance(const Eigen::Vector3f& p, const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                            const Eigen::Vector3f& c) {
  const Eigen::Vector3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.norm();  // vertex a
  const Eigen::Vector3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.norm();  // vertex b
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).norm();  // edge ab
  const Eigen::Vector3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.norm();  // vertex c
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).norm();  // edge ac
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();  // edge bc
  }
  const float denom = 1.0f / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();  // inside
}

struct SurfaceDistance::Index {
  const TriangleMesh* mesh = nullptr;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  float max_reach = 0.0f;  // largest centroid-to-vertex distance
};

SurfaceDistance::SurfaceDistance(const TriangleMesh& model) : index_(std::make_unique<Index>()) {
  index_->mesh = &model;
  const bool mesh = !model.faces.empty();
  if (mesh) {
    for (const auto& f : model.faces) {
      const Eigen::Vector3f& a = model.vertices[static_cast<std::size_t>(f[0])];
      const Eigen::Vector3f& b = model.vertices[static_cast<std::size_t>(f[1])];
      const Eigen::Vector3f& c = model.vertices[static_cast<std::size_t>(f[2])];
      const Eigen::Vector3f g = (a + b + c) / 3.0f;
      index_->max_reach = std::max({index_->max_reach, (a - g).norm(), (b - g).norm(), (c - g).norm()});
      index_->cloud->push_back({g.x(), g.y(), g.z()});
    }
  } else {
    for (const auto& v : model.vertices) index_->cloud->push_back({v.x(), v.y(), v.z()});
  }
  if (index_->cloud->empty()) throw std::invalid_argument("SurfaceDistance: empty model");
  index_->tree.setInputCloud(index_->cloud);
}

SurfaceDistance::~SurfaceDistance() = default;

float SurfaceDistance::operator()(const Eigen::Vector3f& p) const {
  const pcl::PointXYZ q(p.x(), p.y(), p.z());
  std::vector<int> idx(1);
  std::vector<float> d2(1);
  index_->tree.nearestKSearch(q, 1, idx, d2);
  const TriangleMesh& m = *index_->mesh;
  if (m.faces.empty()) return std::sqrt(d2[0]);
  // The closest triangle is no farther than the nearest centroid's triangle,
  // so its centroid lies within that distance plus the largest reach.
  auto tri = [&](int k) {
    const auto& f = m.faces[static_cast<std::size_t>(k)];
    return pointTriangleDistance(p, m.vertices[static_cast<std::size_t>(f[0])], m.vertices[static_cast<std::size_t>(f[1])],
                                 m.vertices[static_cast<std::size_t>(f[2])]);
  };
  float best = tri(idx[0]);
  std::vector<int> near;
  std::vector<float> nd2;
  index_->tree.radiusSearch(q, static_cast<double>(best + index_->max_reach), near, nd2);
  for (int k : near) best = std::min(best, tri(k));
  return best;
}

std::vector<Eigen::Vector3f> sampleSurface(const TriangleMesh& model, float spacing) {
  if (model.faces.empty()) return model.vertices;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);
  std::vector<Eigen::Vector3f> out;
  for (const auto& f : model.faces) {
    const Eigen::Vector3f& a = model.vertices[static_cast<std::size_t>(f[0])];
    const Eigen::Vector3f& b = model.vertices[static_cast<std::size_t>(f[1])];
    const Eigen::Vector3f& c = model.vertices[static_cast<std::size_t>(f[2])];
    const float area = 0.5f * (b - a).cross(c - a).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(area / (spacing * spacing))));
    for (int k = 0; k < n; ++k) {
      float r1 = uni(rng), r2 = uni(rng);
      if (r1 + r2 > 1.0f) {
        r1 = 1.0f - r1;
        r2 = 1.0f - r2;
      }
      out.push_back(a + r1 * (b - a) + r2 * (c - a));
    }
  }
  return out;
}

std::vector<GroundTruthModel> readModels(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw InputError(dir, "models folder not found");
  std::vector<GroundTruthModel> models;
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(dir)) entries.push_back(e.path());
  std::sort(entries.begin(), entries.end());
  for (const fs::path& p : entries) {
    if (p.extension() == ".ply") {
      GroundTruthModel m{p.stem().string(), io::readMeshPly(p)};
      if (m.mesh.vertices.empty()) throw InputError(p, "model has no vertices");
      models.push_back(std::move(m));
    } else if (fs::exists(p / "points.xyz")) {
      std::ifstream in(p / "points.xyz");
      GroundTruthModel m{p.filename().string(), {}};
      std::string line;
      std::size_t n = 0;
      while (std::getline(in, line)) {
        ++n;
        std::istringstream ls(line);
        float x, y, z;
        if (!(ls >> x >> y >> z)) {
          if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
          throw InputError(p / "points.xyz", n, "expected x y z");
        }
        if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
          throw InputError(p / "points.xyz", n, "point is not finite");
        }
        m.mesh.vertices.emplace_back(x, y, z);
      }
      if (m.mesh.vertices.empty()) throw InputError(p / "points.xyz", "no points");
      models.push_back(std::move(m));
    }
  }
  if (models.empty()) throw InputError(dir, "no models (<name>.ply or <name>/points.xyz)");
  return models;
}

namespace {

pcl::PointCloud<pcl::PointXYZ>::Ptr toCloud(const std::vector<Eigen::Vector3f>& pts) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr c(new pcl::PointCloud<pcl::PointXYZ>);
  c->reserve(pts.size());
  for (const auto& p : pts) c->push_back({p.x(), p.y(), p.z()});
  return c;
}

double meanDistance(const SurfaceDistance& d, const std::vector<Eigen::Vector3f>& pts) {
  double s = 0.0;
  for (const auto& p : pts) s += static_cast<double>(d(p));
  return pts.empty() ? 0.0 : s / static_cast<double>(pts.size());
}

}  // namespace

ReconResult evaluateReconstruction(const fs::path& run_dir, const fs::path& models_dir, const fs::path& gt_trajectory,
                                   const ReconOptions& options) {
  const fs::path table_file = run_dir / "instances.json";
  if (!fs::exists(table_file)) throw InputError(table_file, "not found (run with detections)");
  const json::Value table = json::parseFile(table_file);
  const Trajectory gt = io::readTrajectory(gt_trajectory);
  const Trajectory est = io::readTrajectory(run_dir / "trajectory.txt");
  AteResult ate;
  try {
    ate = computeAte(gt, est);
  } catch (const std::invalid_argument& e) {
    throw InputError(run_dir / "trajectory.txt", std::string(e.what()) + " (ground truth " + gt_trajectory.string() + ")");
  }
  const std::vector<GroundTruthModel> models = readModels(models_dir);
  pcl::console::setVerbosityLevel(pcl::console::L_ERROR);  // ICP's warnings are not the user's business
  std::vector<std::unique_ptr<SurfaceDistance>> distance;
  for (const auto& m : models) distance.push_back(std::make_unique<SurfaceDistance>(m.mesh));
  const Eigen::Matrix4f align = ate.alignment.matrix().cast<float>();
  ReconResult res;
  double sum = 0.0;
  try {
    for (const auto& e : table.arrayAt("instances")) {
      ObjectError o;
      o.id = static_cast<int>(e.numberAt("id"));
      o.class_name = e.stringAt("class");
      std::vector<Eigen::Vector3f> pts = io::readPlyPoints(run_dir / e.stringAt("file"));
      for (auto& p : pts) p = (align * p.homogeneous()).head<3>();
      if (pts.empty()) {  // an object without points matches no model: counted, never left out
        res.unmatched.push_back(o.id);
        continue;
      }
      // The object's model: the one its points lie closest to (median distance).
      std::size_t best = 0;
      double best_median = std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < models.size(); ++k) {
        std::vector<double> d;
        for (std::size_t i = 0; i < pts.size(); i += std::max<std::size_t>(1, pts.size() / 200))
          d.push_back(static_cast<double>((*distance[k])(pts[i])));
        const double med = median(d);
        if (med < best_median) {
          best_median = med;
          best = k;
        }
      }
      if (best_median > options.max_model_distance) {
        res.unmatched.push_back(o.id);
        continue;
      }
      o.model = models[best].name;
      o.points = pts.size();
      const SurfaceDistance& dist = *distance[best];
      o.mean_before_icp_mm = 1000.0 * meanDistance(dist, pts);
      if (options.icp && pts.size() >= 10) {
        pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
        icp.setInputSource(toCloud(pts));
        icp.setInputTarget(toCloud(sampleSurface(models[best].mesh, 0.002f)));
        icp.setMaxCorrespondenceDistance(options.icp_max_distance);
        icp.setMaximumIterations(options.icp_iterations);
        icp.setTransformationEpsilon(1e-10);
        pcl::PointCloud<pcl::PointXYZ> aligned;
        icp.align(aligned);
        if (icp.hasConverged()) {
          const Eigen::Matrix4f T = icp.getFinalTransformation();
          for (auto& p : pts) p = (T * p.homogeneous()).head<3>();
        }
      }
      o.mean_mm = 1000.0 * meanDistance(dist, pts);
      sum += o.mean_mm;
      res.objects.push_back(o);
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::runtime_error& ex) {
    throw InputError(table_file, ex.what());
  }
  if (!res.objects.empty()) res.mean_mm = sum / static_cast<double>(res.objects.size());
  return res;
}

void requireMatchedObject(const ReconResult& r, const std::filesystem::path& run_dir,
                          const std::filesystem::path& models_dir) {
  if (!r.objects.empty()) return;
  throw InputError(run_dir, "no object matched a model of " + models_dir.string() + " (" +
                                std::to_string(r.unmatched.size()) +
                                " objects, none within reach of a model after the trajectory alignment)");
}

}  // namespace instamap::eval
