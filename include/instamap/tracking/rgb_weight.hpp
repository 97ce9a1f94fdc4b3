#pragma once
/// Where the photometric weight w_rgb of E = E_icp + w_rgb E_rgb comes from.
#include <memory>
#include <optional>
#include <string>

#include <filesystem>
#include <vector>

#include <opencv2/core.hpp>

#include "instamap/tracking/rgb_features.hpp"
#include "instamap/util/json.hpp"

namespace instamap::tracking {

struct WeightContext {
  std::size_t frame_index = 0;
  const cv::Mat* rgb = nullptr;           ///< the live colour image (CV_8UC3)
  const cv::Mat* depth = nullptr;         ///< the live depth image (CV_16UC1), may be null
  std::optional<double> predicted_weight;  ///< "weight" of the frame's predictions file
};

class RgbWeightProvider {
public:
  virtual ~RgbWeightProvider() = default;
  virtual double weight(const WeightContext& context) = 0;
  virtual std::string describe() const = 0;
};

/// The same weight for every frame.
class ConstantRgbWeight : public RgbWeightProvider {
public:
  explicit ConstantRgbWeight(double w) : w_(w) {}
  double weight(const WeightContext&) override { return w_; }
  std::string describe() const override;

private:
  double w_;
};

/// The predictions file's per-frame "weight" (the paper's CNN branch output)
/// times w_max; frames without one use the fallback.
class PredictedRgbWeight : public RgbWeightProvider {
public:
  PredictedRgbWeight(double w_max, double fallback) : w_max_(w_max), fallback_(fallback) {}
  double weight(const WeightContext& c) override {
    return c.predicted_weight ? *c.predicted_weight * w_max_ : fallback_;
  }
  std::string describe() const override;

private:
  double w_max_, fallback_;
};

/// The learned weight's model file (JSON): logistic regression on
/// standardised features, w_rgb = p * w_max.
struct RgbWeightModel {
  std::vector<std::string> features;  ///< must equal rgbFeatureNames()
  std::vector<double> mean, scale, coefficients;
  double intercept = 0.0;
  double w_max = 0.01;
  json::Value training;  ///< how it was trained (free-form summary)
  /// p(photometry helps | features) for a full feature vector.
  double probability(const std::vector<double>& features) const;
};

/// Reads and validates a model file (names, lengths, finite values, w_max >= 0).
/// Throws InputError naming the file.
RgbWeightModel readRgbWeightModel(const std::filesystem::path& file);
json::Value rgbWeightModelToJson(const RgbWeightModel& model);

/// w_rgb = p * w_max with p from the model on this frame's features (and
/// their change from the previous frame seen by this provider).
class LearnedRgbWeight : public RgbWeightProvider {
public:
  LearnedRgbWeight(RgbWeightModel model, std::string source);
  double weight(const WeightContext& c) override;
  std::string describe() const override;
  double lastProbability() const { return last_p_; }

private:
  RgbWeightModel model_;
  std::string source_;
  std::vector<double> previous_;
  double last_p_ = 0.0;
};

/// The shipped learned-weight model: <prefix>/share/instamap/models/rgb_weight.json
/// next to the installed library, else the source tree's models/rgb_weight.json.
std::filesystem::path defaultRgbWeightModel();

/// A provider from its textual spec, as `instamap run --rgb-weight` and the
/// Python API take it: "" or "const:W" (W >= 0; "" = default_w),
/// "predictions" (the frame's predicted weight times default_w), "learned"
/// (the shipped model) or "learned:FILE". A malformed spec throws
/// std::invalid_argument "<what>: ..."; an unreadable model InputError.
std::unique_ptr<RgbWeightProvider> makeRgbWeightProvider(const std::string& spec, double default_w,
                                                         const std::string& what = "--rgb-weight");

}  // namespace instamap::tracking
