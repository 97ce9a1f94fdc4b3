#include "support/test_support.hpp"

#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <unistd.h>

#include "instamap/core/error.hpp"
#include "instamap/semantics/segmenter.hpp"

namespace instamap::test {

TempDir::TempDir() {
  std::string tmpl = (std::filesystem::temp_directory_path() / "instamap-test-XXXXXX").string();
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  if (!mkdtemp(buf.data())) throw std::runtime_error("mkdtemp failed");
  path_ = buf.data();
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

void writeText(const std::filesystem::path& file, const std::string& text) {
  std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << text;
}

std::string readText(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

synth::SynthConfig smallSynthConfig(int frames, int width, int height) {
  synth::SynthConfig c;
  c.frames = frames;
  c.width = width;
  c.height = height;
  return c;
}

synth::SynthSummary makeSmallSequence(const std::filesystem::path& dir, int frames, int width, int height) {
  return synth::writeSyntheticSequence(dir, smallSynthConfig(frames, width, height));
}

std::vector<Pose> mapWithPredictions(pipeline::Mapper& mapper, const io::Sequence& seq) {
  mapper.enableSemantics();
  semantics::PredictionsSegmenter seg(seq.dir() / "predictions", true);
  std::vector<Pose> poses;
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const auto f = seq.load(i);
    const auto det = seg.segment({i, f.info.stem, f.rgb.size(), &f.rgb});
    poses.push_back(mapper.process(f.rgb, f.depth, std::nullopt, det ? &*det : nullptr).pose);
  }
  return poses;
}

SmallSemanticRun::SmallSemanticRun(int frames, int w, int h)
    : width(w),
      height(h),
      seq([&] {
        makeSmallSequence(tmp / "seq", frames, w, h);
        return io::Sequence::open(tmp / "seq");
      }()),
      mapper(cfg, seq.camera(), w, h, std::make_unique<tracking::ConstantRgbWeight>(cfg.pipeline.rgb_weight)),
      cams(mapWithPredictions(mapper, seq)) {}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::filesystem::path dataDir() {
  const char* env = std::getenv("INSTAMAP_DATA_DIR");
  const std::filesystem::path p = env && *env ? env : INSTAMAP_DATA_DIR;
  return std::filesystem::is_directory(p) ? std::filesystem::canonical(p) : std::filesystem::path();
}

cv::Mat noisySteppedDepth(int rows, int step_row, unsigned seed) {
  cv::Mat d(rows, 643, CV_32F);
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.004f);
  std::uniform_real_distribution<float> hole(0.0f, 1.0f);
  for (int v = 0; v < d.rows; ++v)
    for (int u = 0; u < d.cols; ++u) {
      float z = 1.0f + 0.002f * static_cast<float>(u) + (u > 300 && v > step_row ? -0.4f : 0.0f);
      z += noise(rng);
      d.at<float>(v, u) = hole(rng) < 0.08f || (u > 500 && u < 520) ? 0.0f : z;
    }
  return d;
}

}  // namespace instamap::test
