#include "instamap/io/predictions.hpp"

#include <cmath>

#include <opencv2/imgcodecs.hpp>

#include "instamap/core/error.hpp"
#include "instamap/util/json.hpp"

namespace fs = std::filesystem;

namespace instamap::io {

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
    if (!cv::imwrite((dir / mask_name).string(), inst.mask, {cv::IMWRITE_PNG_COMPRESSION, 3})) {
      throw InputError(dir / mask_name, "cannot write mask");
    }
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
    for (const auto& c : doc.at("classes").asArray()) fp.classes.push_back(c.asString());
    if (fp.classes.size() < 2) throw std::runtime_error("'classes' needs background and at least one class");
    if (const json::Value* w = doc.find("weight"); w && !w->isNull()) {
      const double weight = w->asNumber();
      if (!(weight >= 0.0)) throw std::runtime_error("'weight' must be a non-negative number");
      fp.weight = weight;
    }
    const auto& instances = doc.at("instances").asArray();
    for (std::size_t k = 0; k < instances.size(); ++k) {
      const auto& e = instances[k];
      const std::string where = "instance " + std::to_string(k) + ": ";
      PredictedInstance inst;
      inst.mask_file = e.at("mask").asString();
      for (const auto& p : e.at("class_probs").asArray()) inst.class_probs.push_back(p.asNumber());
      if (inst.class_probs.size() != fp.classes.size()) {
        throw std::runtime_error(where + "class_probs has " + std::to_string(inst.class_probs.size()) +
                                 " entries but there are " + std::to_string(fp.classes.size()) + " classes");
      }
      double sum = 0.0;
      for (double p : inst.class_probs) {
        if (!(p >= 0.0 && p <= 1.0)) throw std::runtime_error(where + "class probability outside [0, 1]");
        sum += p;
      }
      if (std::abs(sum - 1.0) > 1e-3) {
        throw std::runtime_error(where + "class_probs sum to " + std::to_string(sum) + ", not 1");
      }
      if (const json::Value* s = e.find("score")) inst.score = s->asNumber();
      const fs::path mask_path = dir / inst.mask_file;
      if (!fs::exists(mask_path)) throw InputError(mask_path, "mask file not found (listed in " + file.filename().string() + ")");
      inst.mask = cv::imread(mask_path.string(), cv::IMREAD_UNCHANGED);
      if (inst.mask.empty()) throw InputError(mask_path, "cannot decode mask image");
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
  const json::Value* w = doc.find("weight");
  if (!w || w->isNull()) return std::nullopt;
  if (!w->isNumber() || !(w->asNumber() >= 0.0)) throw InputError(file, "'weight' must be a non-negative number");
  return w->asNumber();
}

}  // namespace instamap::io
