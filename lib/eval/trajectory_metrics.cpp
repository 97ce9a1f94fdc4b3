#include "instamap/eval/trajectory_metrics.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "instamap/io/tum_list.hpp"

namespace instamap::eval {
namespace {

/// The TUM tools read trajectories into a dict keyed by timestamp: sorted
/// stamps, the last pose of a repeated stamp.
void asDict(const Trajectory& t, std::vector<double>& stamps, std::vector<Pose>& poses) {
  std::map<double, Pose> d;
  for (const auto& sp : t) d[sp.timestamp] = sp.pose;
  for (const auto& [stamp, pose] : d) {
    stamps.push_back(stamp);
    poses.push_back(pose);
  }
}

/// evaluate_rpe.py's find_closest_index, including its tie behaviour.
std::size_t findClosestIndex(const std::vector<double>& L, double t) {
  std::size_t beginning = 0, end = L.size(), best = 0;
  double difference = std::abs(L[0] - t);
  while (beginning < end) {
    const std::size_t middle = (end + beginning) / 2;
    if (std::abs(L[middle] - t) < difference) {
      difference = std::abs(L[middle] - t);
      best = middle;
    }
    if (t == L[middle]) return middle;
    if (L[middle] > t) {
      end = middle;
    } else {
      beginning = middle + 1;
    }
  }
  return best;
}

struct Stats {
  double rmse, mean, median, max, min;
};

Stats stats(const std::vector<double>& e) {
  double sq = 0.0, sum = 0.0;
  for (double x : e) {
    sq += x * x;
    sum += x;
  }
  const double n = static_cast<double>(e.size());
  return {std::sqrt(sq / n), sum / n, median(e), *std::max_element(e.begin(), e.end()),
          *std::min_element(e.begin(), e.end())};
}

}  // namespace

std::optional<DeltaUnit> parseDeltaUnit(const std::string& text) {
  if (text == "s") return DeltaUnit::Seconds;
  if (text == "frames" || text == "f") return DeltaUnit::Frames;
  return std::nullopt;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

Pose hornAlign(const Eigen::Matrix3Xd& model, const Eigen::Matrix3Xd& data) {
  const Eigen::Vector3d mu_m = model.rowwise().mean(), mu_d = data.rowwise().mean();
  const Eigen::Matrix3Xd m = model.colwise() - mu_m, d = data.colwise() - mu_d;
  // W = sum_i m_i d_i^T; with W^T = U S V^T the rotation is U diag(1,1,±1) V^T.
  const Eigen::Matrix3d W = m * d.transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(W.transpose(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) S(2, 2) = -1;
  Pose T = Pose::Identity();
  T.linear() = svd.matrixU() * S * svd.matrixV().transpose();
  T.translation() = mu_d - T.linear() * mu_m;
  return T;
}

AteResult computeAte(const Trajectory& gt_in, const Trajectory& est_in, const AteOptions& o) {
  std::vector<double> tg, te;
  std::vector<Pose> pg, pe;
  asDict(gt_in, tg, pg);
  asDict(est_in, te, pe);
  const auto matches = io::associate(tg, te, o.max_dt, o.offset);
  if (matches.size() < 3) {
    throw std::invalid_argument("only " + std::to_string(matches.size()) +
                                " timestamp pairs matched within " + std::to_string(o.max_dt) +
                                " s; at least 3 are needed for ATE");
  }
  AteResult r;
  r.pairs = matches.size();
  r.gt_xyz.resize(3, static_cast<Eigen::Index>(r.pairs));
  Eigen::Matrix3Xd est_xyz(3, static_cast<Eigen::Index>(r.pairs));
  for (std::size_t k = 0; k < r.pairs; ++k) {
    const auto [i, j] = matches[k];
    r.gt_stamps.push_back(tg[i]);
    r.est_stamps.push_back(te[j]);
    r.gt_xyz.col(static_cast<Eigen::Index>(k)) = pg[i].translation();
    est_xyz.col(static_cast<Eigen::Index>(k)) = pe[j].translation() * o.scale;
  }
  r.alignment = hornAlign(est_xyz, r.gt_xyz);
  r.est_xyz_aligned = r.alignment * est_xyz;
  r.errors.resize(r.pairs);
  for (std::size_t k = 0; k < r.pairs; ++k) {
    const auto c = static_cast<Eigen::Index>(k);
    r.errors[k] = (r.est_xyz_aligned.col(c) - r.gt_xyz.col(c)).norm();
  }
  const Stats s = stats(r.errors);
  r.rmse = s.rmse;
  r.mean = s.mean;
  r.median = s.median;
  r.max = s.max;
  r.min = s.min;
  return r;
}

RpeResult computeRpe(const Trajectory& gt_in, const Trajectory& est_in, const RpeOptions& o) {
  std::vector<double> sg, se;
  std::vector<Pose> pg, pe;
  asDict(gt_in, sg, pg);
  asDict(est_in, se, pe);
  if (sg.size() < 2 || se.size() < 2) {
    throw std::invalid_argument("RPE needs at least 2 poses in each trajectory");
  }
  // Overlap check of evaluate_rpe.py.
  std::vector<double> overlap;
  for (double t_est : se) {
    const double t_gt = sg[findClosestIndex(sg, t_est + o.offset)];
    const double t_back = se[findClosestIndex(se, t_gt - o.offset)];
    if (std::find(overlap.begin(), overlap.end(), t_back) == overlap.end()) overlap.push_back(t_back);
  }
  if (overlap.size() < 2) {
    throw std::invalid_argument("the trajectories' timestamps hardly overlap");
  }
  std::vector<double> index(se.size());
  for (std::size_t i = 0; i < se.size(); ++i) {
    index[i] = o.unit == DeltaUnit::Seconds ? se[i] : static_cast<double>(i);
  }
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < se.size(); ++i) {
    const std::size_t j = findClosestIndex(index, index[i] + o.delta);
    if (j != se.size() - 1) pairs.emplace_back(i, j);
  }
  std::vector<double> dts;
  for (std::size_t i = 1; i < sg.size(); ++i) dts.push_back(sg[i] - sg[i - 1]);
  const double gt_max_dt = 2.0 * median(dts);

  std::vector<double> trans, rot;
  for (const auto& [i, j] : pairs) {
    const std::size_t g0 = findClosestIndex(sg, se[i] + o.offset);
    const std::size_t g1 = findClosestIndex(sg, se[j] + o.offset);
    if (std::abs(sg[g0] - (se[i] + o.offset)) > gt_max_dt ||
        std::abs(sg[g1] - (se[j] + o.offset)) > gt_max_dt)
      continue;
    Pose rel_est = pe[i].inverse() * pe[j];
    rel_est.translation() *= o.scale;
    const Pose rel_gt = pg[g0].inverse() * pg[g1];
    const Pose err = rel_est.inverse() * rel_gt;
    trans.push_back(err.translation().norm());
    const double c = std::clamp((err.linear().trace() - 1.0) / 2.0, -1.0, 1.0);
    rot.push_back(std::acos(c) * 180.0 / M_PI);
  }
  if (trans.size() < 2) {
    throw std::invalid_argument("fewer than 2 pose pairs matched the ground truth at delta " +
                                std::to_string(o.delta));
  }
  RpeResult r;
  r.pairs = trans.size();
  const Stats st = stats(trans), sr = stats(rot);
  r.trans_rmse = st.rmse;
  r.trans_mean = st.mean;
  r.trans_median = st.median;
  r.trans_max = st.max;
  r.rot_rmse_deg = sr.rmse;
  r.rot_mean_deg = sr.mean;
  r.rot_median_deg = sr.median;
  r.rot_max_deg = sr.max;
  return r;
}

}  // namespace instamap::eval
