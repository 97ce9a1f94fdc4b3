#pragma once
/// Where the photometric weight w_rgb of E = E_icp + w_rgb E_rgb comes from.
#include <memory>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace instamap::tracking {

struct WeightContext {
  std::size_t frame_index = 0;
  const cv::Mat* rgb = nullptr;           ///< the live colour image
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

}  // namespace instamap::tracking
