#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include <omp.h>
#include <unistd.h>

#include "args.hpp"
#include "commands.hpp"
#include "instamap/core/error.hpp"
#include "instamap/io/run_folder.hpp"
#include "instamap/io/sequence.hpp"
#include "instamap/util/atomic_file.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "instamap/learn/logistic_regression.hpp"
#include "instamap/pipeline/weight_labelling.hpp"
#include "instamap/tracking/rgb_weight.hpp"

namespace instamap::cli {

int cmdTrainWeight(const ArgList& argv) {
  std::vector<std::string> sequences;
  std::string out, gt_name = "groundtruth.txt", labels_csv;
  double max_t = 0.01, max_r = 1.0, l2 = 1.0, w_max = pipeline::PipelineConfig{}.rgb_weight;
  int folds = 5, seed = 1, threads = 0;
  bool quiet = false;
  Args a("train-weight",
         "Train the learned photometric weight: each frame of each sequence is tracked against the previous\n"
         "frame's model prediction (map built at the ground-truth poses) with the photometric term only, and\n"
         "labelled 1 when the relative pose agrees with the ground truth within --max-translation and\n"
         "--max-rotation. A logistic regression on the frame's image features (L2, Newton/IRLS) is fitted\n"
         "and written with its k-fold cross-validated accuracy and ROC AUC.");
  a.positionals("SEQUENCE", "sequence folders (TUM layout, with ground truth)", &sequences)
      .option("--out", "FILE", "model file to write (JSON)", &out)
      .option("--max-translation", "M", "label-1 threshold on the relative translation error (m)", &max_t)
      .option("--max-rotation", "DEG", "label-1 threshold on the relative rotation error (degrees)", &max_r)
      .option("--l2", "LAMBDA", "L2 penalty on the coefficients", &l2)
      .option("--folds", "K", "cross-validation folds", &folds)
      .option("--seed", "S", "seed of the fold assignment", &seed)
      .option("--w-max", "W", "w_rgb at p = 1 (pipeline.rgb_weight's default)", &w_max)
      .option("--groundtruth", "NAME", "ground-truth file inside each sequence", &gt_name)
      .option("--labels", "FILE.csv", "also write every frame's label, pose errors and features", &labels_csv)
      .option("--threads", "N", "OpenMP threads (0 = all cores)", &threads)
      .option("--quiet", "no progress output", &quiet);
  if (!a.parse(argv)) return 0;
  if (sequences.empty()) throw UsageError("missing SEQUENCE (see --help)");
  if (out.empty()) throw UsageError("missing --out FILE");
  if (!(max_t > 0) || !(max_r > 0)) throw UsageError("--max-translation and --max-rotation must be positive");
  if (folds < 2) throw UsageError("--folds must be at least 2");
  if (!(l2 >= 0)) throw UsageError("--l2 must be non-negative");
  applyThreads(threads);
  pipeline::MapperConfig cfg;
  if (!(w_max >= 0)) throw UsageError("--w-max: must be non-negative, got " + std::to_string(w_max));
  // The outputs may not overwrite or land inside any input sequence.
  std::vector<std::filesystem::path> inputs(sequences.begin(), sequences.end());
  io::checkOutputFile(out, inputs);
  if (!labels_csv.empty()) {
    io::checkOutputFile(labels_csv, inputs);
    if (io::isWithin(labels_csv, out) && io::isWithin(out, labels_csv)) throw UsageError("--labels and --out name the same file");
  }
  pipeline::WeightLabelConfig lc;
  lc.max_translation_error = max_t;
  lc.max_rotation_error_deg = max_r;

  std::vector<std::vector<double>> rows;
  std::vector<int> labels;
  json::Array per_sequence;
  const bool progress = !quiet && isatty(STDERR_FILENO);
  std::unique_ptr<util::AtomicFile> csv_file;
  if (!labels_csv.empty()) csv_file = std::make_unique<util::AtomicFile>(labels_csv);
  std::ostream* csvp = csv_file ? &csv_file->stream() : nullptr;
  if (csvp) {
    std::ostream& csv = *csvp;
    csv << "sequence,frame,label,lost,translation_error_m,rotation_error_deg";
    for (const auto& n : tracking::rgbFeatureNames()) csv << ',' << n;
    csv << '\n';
  }
  for (const auto& dir : sequences) {
    const io::Sequence seq = io::Sequence::open(dir);
    const std::filesystem::path gt_file = seq.dir() / gt_name;
    const auto gt = pipeline::groundTruthPerFrame(seq, io::readTrajectory(gt_file), gt_file);
    const auto frames = pipeline::labelFrames(seq, gt, cfg, lc, [&](std::size_t d, std::size_t n) {
      if (progress) std::fprintf(stderr, "\r  %s: frame %zu/%zu   ", dir.c_str(), d, n);
    });
    if (progress) std::fprintf(stderr, "\n");
    std::size_t pos = 0;
    for (const auto& f : frames) {
      if (csvp) {
        std::ostream& csv = *csvp;
        csv << std::filesystem::path(dir).filename().string() << ',' << f.index << ',' << f.label << ',' << f.lost << ','
            << f.translation_error << ',' << f.rotation_error_deg;
        for (double x : f.features) csv << ',' << x;
        csv << '\n';
      }
      rows.push_back(f.features);
      labels.push_back(f.label);
      pos += static_cast<std::size_t>(f.label);
    }
    json::Value s;
    s.set("sequence", std::filesystem::path(dir).filename().string());
    s.set("frames", frames.size());
    s.set("positive", pos);
    per_sequence.push_back(s);
    if (!quiet) std::printf("%s: %zu frames, %zu labelled 1 (photometry alone tracks)\n", dir.c_str(), frames.size(), pos);
  }
  std::size_t pos = 0;
  for (int l : labels) pos += static_cast<std::size_t>(l);
  if (pos == 0 || pos == labels.size()) {
    throw InputError("train-weight: all " + std::to_string(labels.size()) + " frames have label " +
                     std::to_string(pos ? 1 : 0) + "; training needs both (e.g. instamap synth --stretches ...)");
  }
  const auto& names = tracking::rgbFeatureNames();
  Eigen::MatrixXd X(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(names.size()));
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t k = 0; k < names.size(); ++k) X(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = rows[i][k];
  learn::LogisticConfig lcfg;
  lcfg.l2 = l2;
  const learn::CrossValidation cv = learn::crossValidate(X, labels, folds, lcfg, static_cast<std::uint64_t>(seed));
  const learn::Standardizer st = learn::Standardizer::fit(X);
  const learn::LogisticModel lm = learn::fitLogistic(st.apply(X), labels, lcfg);

  tracking::RgbWeightModel model;
  model.features = names;
  for (std::size_t k = 0; k < names.size(); ++k) {
    const auto K = static_cast<Eigen::Index>(k);
    model.mean.push_back(st.mean(K));
    model.scale.push_back(st.scale(K));
    model.coefficients.push_back(lm.coefficients(K));
  }
  model.intercept = lm.intercept;
  model.w_max = w_max;
  json::Value t;
  t.set("sequences", per_sequence);
  t.set("frames", labels.size());
  t.set("positive", pos);
  t.set("positive_share", static_cast<double>(pos) / static_cast<double>(labels.size()));
  t.set("label", "1 when photometric-only tracking from the previous ground-truth pose ends within " +
                     std::to_string(max_t) + " m and " + std::to_string(max_r) + " deg of the ground-truth motion");
  t.set("l2", l2);
  t.set("cv_folds", folds);
  t.set("cv_seed", seed);
  t.set("cv_accuracy", cv.accuracy);
  t.set("cv_auc", cv.auc);
  t.set("newton_iterations", lm.iterations);
  model.training = t;
  json::writeFile(out, tracking::rgbWeightModelToJson(model));
  if (csv_file) csv_file->commit();

  std::printf("class balance: %zu of %zu frames labelled 1 (%.1f %%)\n", pos, labels.size(),
              100.0 * static_cast<double>(pos) / static_cast<double>(labels.size()));
  std::printf("%d-fold cross-validation: accuracy %.3f, ROC AUC %.3f\n", folds, cv.accuracy, cv.auc);
  std::printf("coefficients (standardised features), intercept %+.3f:\n", lm.intercept);
  for (std::size_t k = 0; k < names.size(); ++k)
    std::printf("  %-20s %+.3f\n", names[k].c_str(), lm.coefficients(static_cast<Eigen::Index>(k)));
  std::printf("model written to %s (w_max %g)\n", out.c_str(), w_max);
  return 0;
}

}  // namespace instamap::cli
