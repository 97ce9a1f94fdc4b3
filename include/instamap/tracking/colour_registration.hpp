#pragma once
/// Whether the colour image is registered to the depth image: the
/// photometric term's premise (issue 11's default-ATE target).
///
/// E = E_icp + w_rgb E_rgb assumes that a pixel's colour and depth see the
/// same point. A raw Kinect v1 stream (7-Scenes) has colour from a second
/// camera, beside the depth camera and of another field of view; the
/// photometric term then follows the colour image's flow, which is not the
/// depth image's, and biases every pose (7-Scenes 600 frames: 49.97 mm ATE
/// with w_rgb = 0.01 against 37.53 mm with ICP only). The learned weight
/// cannot see this in one image's statistics (the images are sharp and
/// textured). This test looks at the cause directly.
///
/// Where the depth jumps (an occluding contour), the colour changes too, in
/// a registered pair at the same pixels. Per image quadrant, the mean colour
/// gradient magnitude |grad I| over the depth-edge pixels, shifted by every
/// offset s within search_px, peaks at s = 0 when registered. The score of a
/// quadrant is
///   r = mean |grad I|(edges + 0) / max_s mean |grad I|(edges + s)   (<= 1),
/// and the frame's score the mean of its quadrants' (quadrants: a focal
/// mismatch moves the colour by different offsets across the image). A
/// quadrant without a peak (max over mean of the offsets below
/// min_peak_contrast: little texture, or no edges) gives no evidence.
///
/// Measured (2026-12-21, 640x480 frames, level 1, search 10 px, a test every
/// 5th frame of the first 150, median): registered synthetic sequences
/// 0.96-0.98 (photometric stretches and a 2 % focal error in camera.txt
/// included; 10th percentile 0.89), ICL-NUIM 0.97; synthetic colour from a
/// camera 25 mm aside 0.54, also of 0.9x the focal length 0.64; 7-Scenes
/// 0.40; TUM fr1_desk 0.47 (its colour lies off its depth too). See
/// docs/benchmarks.md.
#include <algorithm>
#include <cstddef>
#include <vector>

#include <opencv2/core.hpp>

namespace instamap::tracking {

struct ColourRegistrationConfig {
  bool enabled = true;              ///< false: w_rgb as the weight provider gives it
  int interval = 10;                ///< frames between tests (registration does not change within a run), [1, 10000]
  int level = 1;                    ///< pyramid level tested (1: 320x240 of 640x480), [0, 2]
  int search_px = 10;               ///< offsets searched, pixels of that level, [1, 32]
  double depth_step = 0.05;         ///< a depth edge: neighbours differing by more than this share of the nearer depth, (0, 1]
  double min_peak_contrast = 1.2;   ///< a quadrant counts when its best offset beats the offsets' mean by this factor, [1, 10]
  int window = 9;                   ///< tests in the running median, [1, 1000]
  int min_tests = 3;                ///< tests before the weight changes, [1, 1000]
  double registered_above = 0.85;   ///< median score at or above: the full w_rgb, (0, 1]
  double unregistered_below = 0.7;  ///< median score at or below: w_rgb 0 (linear between), < registered_above
};

struct RegistrationTest {
  bool evidence = false;  ///< at least one quadrant had a peak
  double score = 1.0;     ///< mean r over the quadrants with a peak (1 = registered)
  int quadrants = 0;      ///< quadrants with a peak
};

/// The score of one frame: `grad_x`, `grad_y` the intensity gradients
/// (CV_32F), `depth` (CV_32F metres, 0 = none) of the same level.
RegistrationTest registrationTest(const cv::Mat& grad_x, const cv::Mat& grad_y, const cv::Mat& depth,
                                  const ColourRegistrationConfig& config);

/// The weight's factor for a median score: 1 at or above registered_above,
/// 0 at or below unregistered_below, linear between.
double registrationFactor(double score, const ColourRegistrationConfig& config);

/// The running median of the last `window` tests with evidence, and the factor it gives.
class ColourRegistration {
public:
  explicit ColourRegistration(const ColourRegistrationConfig& config = {}) : config_(config) {}
  /// Whether frame `index` is due for a test.
  bool due(int index) const { return config_.enabled && index % std::max(1, config_.interval) == 0; }
  void add(const RegistrationTest& t);
  /// The factor for the next frames' w_rgb (1 before min_tests tests or when disabled).
  double factor() const;
  double median() const;  ///< of the window (the upper middle one for an even count); 1 before the first test
  std::size_t tests() const { return tests_; }
  const ColourRegistrationConfig& config() const { return config_; }

private:
  ColourRegistrationConfig config_;
  std::vector<double> recent_;  // ring of the last `window` scores
  std::size_t tests_ = 0;
};

}  // namespace instamap::tracking
