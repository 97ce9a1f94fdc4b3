#pragma once
/// The per-pixel part of one Gauss-Newton system of the joint tracker
/// (ElasticFusion Eqs. 2 and 4): a plain reference in double and a Highway
/// SIMD version of whole rows in float lanes (gauss_newton_simd.cpp), both
/// reading the same inputs. Internal to the library.
#include <cstddef>

#include "instamap/tracking/joint_tracker.hpp"

namespace instamap::tracking::detail {

/// Sums of one system: JtJ upper triangle (21), Jtr (6), icp r^2, rgb r^2,
/// icp pairs, rgb pairs.
constexpr int kAcc = 21 + 6 + 4;
constexpr int kIcpSq = 27, kRgbSq = 28, kIcpN = 29, kRgbN = 30;

/// Everything the per-pixel loop reads. Images are dense row-major CV_32F
/// planes (vertex and normal maps three floats per pixel, NaN x = invalid).
struct GaussNewtonInputs {
  const float* live_vertex;
  const float* live_normal;
  const float* live_intensity;
  int width, height;
  const float* model_vertex;
  const float* model_normal;
  const float* model_depth;
  const float* model_intensity;
  const float* model_grad_x;
  const float* model_grad_y;
  int model_width, model_height;
  double R[9], t[3];        ///< estimate, camera to world (row-major)
  double R_cw[9], t_cw[3];  ///< world to the model camera
  double fx, fy, cx, cy;
  double max_d2, min_cos, min_g2, huber_k, depth_gate;
  double w_icp, w_rgb;      ///< w_rgb = 0: no photometric term
  /// The SIMD rows gather every model sample, never loading a run of
  /// consecutive model pixels contiguously (the tests check both give the
  /// same sums, bit for bit).
  bool gather_only = false;
};

/// The inputs JointTracker::buildSystem passes (its images and poses, the
/// config's thresholds).
GaussNewtonInputs gaussNewtonInputs(const TrackerConfig& config, const preprocess::Level& live,
                                    const map::ModelLevel& model, const Pose& model_pose, const Pose& T, double w_rgb,
                                    double rgb_sigma, double w_icp);

/// Adds pixel (u, v)'s ICP and photometric terms to acc (the reference).
void accumulatePixel(const GaussNewtonInputs& in, int u, int v, double* acc);

/// Adds row v's terms to acc with the best SIMD target, pixels [0, n) with n
/// a multiple of the lane count; returns n (the caller adds the rest with
/// accumulatePixel). Sums are in float lanes per row, added to acc in double.
int accumulateRowSimd(const GaussNewtonInputs& in, int v, double* acc);

}  // namespace instamap::tracking::detail
