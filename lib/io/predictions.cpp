#include "instamap/io/predictions.hpp"

#include <cmath>

#include <opencv2/imgcodecs.hpp>

#include "instamap/core/error.hpp"
#include "instamap/io/image_file.hpp"
#include "instamap/util/json.hpp"

namespace fs = std::filesystem;

namespace instamap::io {
namespace {

/// The optional per-frame photometric weight of a predictions document.
std::optional<double> predictedWeight(const json::Value& doc) {
  const json::Value* w = doc.find("weight");
  if (!w || w->isNull()) return std::nullopt;
  if (!w->isNumber() || !(w->asNumber() >= 0.0) || !std::isfinite(w->asNumber())) {
    throw std::runtime_error("'weight' must be a non-negative number");
  }
  return w->asNumber();
}

}  // namespace

void writePredictions(const fs::path& dir, const std::string& stem, const FramePredictions& fp) {
  json::Value doc;
  json::Array classes;
  for (const auto& c : fp.classes) classes.emplace_back(c);
  doc.set("classes", classes);
  if (fp.weight) doc.set("weight", *fp.weight);
  json::Array instances;
  for (std::size_t k = 0; k < fp.instances.size(); ++k) {
    const auto& inst = fp.instances[k];
    const std::string mask_name = stem + "_" + std::to_string(k) + ".png";
    writeImage(dir / mask_name, inst.mask, {cv::IMWRITE_PNG_COMPRESSION, 3});
    json::Value entry;
    entry.set("mask", mask_name);
    json::Array probs;
    for (double p : inst.class_probs) probs.emplace_back(p);
    entry.set("class_probs", probs);
    entry.set("score", inst.score);
    instances.push_back(entry);
  }
  doc.set("instances", instances);
  json::writeFile(dir / (stem + ".json"), doc, 1);
}

std::optional<FramePredictions> readPredictions(const fs::path& dir, const std::string& stem,
                                                cv::Size image_size) {
  const fs::path file = dir / (stem + ".json");
  if (!fs::exists(file)) return std::nullopt;
  const json::Value doc = json::parseFile(file);
  FramePredictions fp;
  try {
    if (!doc.isObject()) throw std::runtime_error("the predictions must be a JSON object");
    fp.classes = doc.stringsAt("classes");
    if (fp.classes.size() < 2) throw std::runtime_error("'classes' needs background and at least one class");
    fp.weight = predictedWeight(doc);
    const auto& instances = doc.arrayAt("instances");
    for (std::size_t k = 0; k < instances.size(); ++k) {
      const auto& e = instances[k];
      const std::string where = "instances[" + std::to_string(k) + "]: ";
      if (!e.isObject()) throw std::runtime_error(where + "must be an object");
      PredictedInstance inst;
      try {
        inst.mask_file = e.stringAt("mask");
        inst.class_probs = e.numbersAt("class_probs");
        if (const json::Value* s = e.find("score")) {
          if (!s->isNumber() || !std::isfinite(s->asNumber())) throw std::runtime_error("'score' must be a number");
          inst.score = s->asNumber();
        }
      } catch (const InputError&) {
        throw;
      } catch (const std::runtime_error& ex) {
        throw std::runtime_error(where + ex.what());
      }
      if (inst.mask_file.empty() || fs::path(inst.mask_file).is_absolute() ||
          inst.mask_file.find("..") != std::string::npos) {
        throw std::runtime_error(where + "'mask' must name a file inside the predictions folder");
      }
      if (inst.class_probs.size() != fp.classes.size()) {
        throw std::runtime_error(where + "class_probs has " + std::to_string(inst.class_probs.size()) +
                                 " entries but there are " + std::to_string(fp.classes.size()) + " classes");
      }
      double sum = 0.0;
      for (double p : inst.class_probs) {
        if (!(p >= 0.0 && p <= 1.0)) throw std::runtime_error(where + "class probability outside [0, 1]");
        sum += p;
      }
      if (std::abs(sum - 1.0) > kClassProbSumTolerance) {
        throw std::runtime_error(where + "class_probs sum to " + std::to_string(sum) + ", not 1");
      }
      const fs::path mask_path = dir / inst.mask_file;
      if (!fs::exists(mask_path)) throw InputError(mask_path, "mask file not found (listed in " + file.filename().string() + ")");
      inst.mask = readImage(mask_path, cv::IMREAD_UNCHANGED, "mask image");
      if (inst.mask.type() != CV_8UC1) throw InputError(mask_path, "mask must be an 8-bit single-channel PNG");
      if (inst.mask.size() != image_size) {
        throw InputError(mask_path, "mask is " + std::to_string(inst.mask.cols) + "x" + std::to_string(inst.mask.rows) +
                                        " but the frame is " + std::to_string(image_size.width) + "x" +
                                        std::to_string(image_size.height));
      }
      fp.instances.push_back(std::move(inst));
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw InputError(file, e.what());
  }
  return fp;
}

std::optional<double> readPredictedWeight(const fs::path& dir, const std::string& stem) {
  const fs::path file = dir / (stem + ".json");
  if (!fs::exists(file)) return std::nullopt;
  const json::Value doc = json::parseFile(file);
  try {
    return predictedWeight(doc);
  } catch (const std::runtime_error& e) {
    throw InputError(file, e.what());
  }
}

}  // namespace instamap::io
