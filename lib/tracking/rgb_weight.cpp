#include "instamap/tracking/rgb_weight.hpp"

#include <cmath>
#include <stdexcept>

#include <dlfcn.h>
#include <sstream>

#include "instamap/core/error.hpp"
#include "instamap/io/tum_list.hpp"
#include "instamap/learn/logistic_regression.hpp"

namespace instamap::tracking {

std::string ConstantRgbWeight::describe() const {
  std::ostringstream s;
  s << "const:" << w_;
  return s.str();
}

std::string PredictedRgbWeight::describe() const {
  std::ostringstream s;
  s << "predictions (w_max " << w_max_ << ", fallback " << fallback_ << ")";
  return s.str();
}

double RgbWeightModel::probability(const std::vector<double>& f) const {
  double z = intercept;
  for (std::size_t i = 0; i < coefficients.size(); ++i) z += coefficients[i] * (f[i] - mean[i]) / scale[i];
  return learn::sigmoid(z);
}

namespace {

std::vector<double> numbers(const json::Value& v, const std::filesystem::path& file, const char* key, std::size_t n) {
  std::vector<double> out;
  for (const double d : v.numbersAt(key)) {
    if (!std::isfinite(d)) throw InputError(file, std::string("'") + key + "' has a non-finite value");
    out.push_back(d);
  }
  if (out.size() != n) {
    throw InputError(file, std::string("'") + key + "' has " + std::to_string(out.size()) + " values for " +
                               std::to_string(n) + " features");
  }
  return out;
}

}  // namespace

RgbWeightModel readRgbWeightModel(const std::filesystem::path& file) {
  const json::Value doc = json::parseFile(file);
  RgbWeightModel m;
  try {
    if (!doc.isObject()) throw std::runtime_error("the model must be a JSON object");
    m.features = doc.stringsAt("features");
    if (m.features != rgbFeatureNames()) {
      throw InputError(file, "'features' differ from this version's (" + std::to_string(rgbFeatureNames().size()) +
                                 " features starting " + rgbFeatureNames().front() + ")");
    }
    const std::size_t n = m.features.size();
    m.mean = numbers(doc, file, "mean", n);
    m.scale = numbers(doc, file, "scale", n);
    m.coefficients = numbers(doc, file, "coefficients", n);
    for (double s : m.scale)
      if (!(s > 0)) throw InputError(file, "'scale' values must be positive");
    m.intercept = doc.numberAt("intercept");
    m.w_max = doc.numberAt("w_max");
    if (!std::isfinite(m.intercept) || !(m.w_max >= 0) || !std::isfinite(m.w_max))
      throw InputError(file, "'intercept' must be finite and 'w_max' non-negative");
    if (const json::Value* t = doc.find("training")) m.training = *t;
  } catch (const InputError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw InputError(file, e.what());
  }
  return m;
}

json::Value rgbWeightModelToJson(const RgbWeightModel& m) {
  auto arr = [](const std::vector<double>& v) {
    json::Array a;
    for (double x : v) a.emplace_back(x);
    return json::Value(a);
  };
  json::Value doc;
  doc.set("model", "logistic regression on standardised features; w_rgb = sigmoid(intercept + coefficients . (x - mean) / scale) * w_max");
  json::Array names;
  for (const auto& f : m.features) names.emplace_back(f);
  doc.set("features", names);
  doc.set("mean", arr(m.mean));
  doc.set("scale", arr(m.scale));
  doc.set("coefficients", arr(m.coefficients));
  doc.set("intercept", m.intercept);
  doc.set("w_max", m.w_max);
  if (!m.training.isNull()) doc.set("training", m.training);
  return doc;
}

LearnedRgbWeight::LearnedRgbWeight(RgbWeightModel model, std::string source)
    : model_(std::move(model)), source_(std::move(source)) {}

double LearnedRgbWeight::weight(const WeightContext& c) {
  if (!c.rgb) return 0.0;
  const std::vector<double> base = frameFeatures(*c.rgb, c.depth ? *c.depth : cv::Mat());
  const std::vector<double> f = withChanges(base, previous_);
  previous_ = base;
  last_p_ = model_.probability(f);
  return last_p_ * model_.w_max;
}

std::string LearnedRgbWeight::describe() const {
  std::ostringstream s;
  s << "learned:" << source_ << " (w_max " << model_.w_max << ")";
  return s.str();
}

std::filesystem::path defaultRgbWeightModel() {
  // Installed: <prefix>/<libdir>/libinstamap.so and <prefix>/share/instamap/models.
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&defaultRgbWeightModel), &info) != 0 && info.dli_fname != nullptr) {
    std::error_code ec;
    const auto lib = std::filesystem::canonical(info.dli_fname, ec);
    if (!ec) {
      const auto installed = lib.parent_path().parent_path() / "share" / "instamap" / "models" / "rgb_weight.json";
      if (std::filesystem::exists(installed, ec)) return installed;
    }
  }
  return std::filesystem::path(INSTAMAP_SOURCE_DIR) / "models" / "rgb_weight.json";
}

std::unique_ptr<RgbWeightProvider> makeRgbWeightProvider(const std::string& spec, double default_w,
                                                         const std::string& what) {
  if (spec.empty()) return std::make_unique<ConstantRgbWeight>(default_w);
  if (spec == "predictions") return std::make_unique<PredictedRgbWeight>(default_w, default_w);
  if (spec == "learned" || spec.rfind("learned:", 0) == 0) {
    if (spec == "learned:") {
      throw std::invalid_argument(what + " learned: needs a model file name (learned:FILE), or use 'learned'");
    }
    const std::filesystem::path file = spec == "learned" ? defaultRgbWeightModel() : std::filesystem::path(spec.substr(8));
    return std::make_unique<LearnedRgbWeight>(readRgbWeightModel(file), file.string());
  }
  if (spec.rfind("const:", 0) == 0) {
    const std::string v = spec.substr(6);
    double w = 0;
    if (!io::parseFiniteDouble(v, w)) throw std::invalid_argument(what + ": '" + v + "' is not a finite number");
    if (w < 0) throw std::invalid_argument(what + ": the weight must be non-negative");
    return std::make_unique<ConstantRgbWeight>(w);
  }
  throw std::invalid_argument(what + ": expected const:VALUE, predictions, learned or learned:FILE, got '" + spec + "'");
}

}  // namespace instamap::tracking
