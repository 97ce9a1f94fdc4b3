#pragma once
// Helpers shared by the unit tests: temporary folders, small files, small
// synthetic sequences.
#include <filesystem>
#include <functional>
#include <string>

#include <vector>

#include "instamap/core/pose.hpp"
#include "instamap/io/sequence.hpp"
#include "instamap/pipeline/mapper.hpp"
#include "instamap/synth/sequence_writer.hpp"

namespace instamap::test {

/// A fresh folder under the system temp dir, removed on destruction.
class TempDir {
public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

private:
  std::filesystem::path path_;
};

void writeText(const std::filesystem::path& file, const std::string& text);
std::string readText(const std::filesystem::path& file);

/// A small synthetic sequence (default 80x60, 4 frames, kinect noise).
synth::SynthConfig smallSynthConfig(int frames = 4, int width = 80, int height = 60);
synth::SynthSummary makeSmallSequence(const std::filesystem::path& dir, int frames = 4, int width = 80,
                                      int height = 60);

/// Maps every frame of `seq` with semantics enabled and the detections of
/// its `predictions` folder (strict); returns the tracked poses.
std::vector<Pose> mapWithPredictions(pipeline::Mapper& mapper, const io::Sequence& seq);

/// A small synthetic sequence (tmp/seq) mapped with its predictions by a
/// default mapper: the map, its poses and the sequence for the checks.
struct SmallSemanticRun {
  explicit SmallSemanticRun(int frames = 30, int width = 320, int height = 240);
  TempDir tmp;
  int width, height;
  io::Sequence seq;
  pipeline::MapperConfig cfg;
  pipeline::Mapper mapper;
  std::vector<Pose> cams;
};

/// Noisy metric depth (CV_32F, 643 wide: a tail on every SIMD lane count):
/// a slanted plane, a 0.4 m step towards the camera right of column 300 and
/// below `step_row`, 8 % random holes and a hole band (columns 501-519).
/// For the SIMD preprocessing kernels' tests.
cv::Mat noisySteppedDepth(int rows, int step_row, unsigned seed);

/// The message of the InputError that `f` throws, "" when it throws none.
std::string errorOf(const std::function<void()>& f);

/// ../shared/data (or $INSTAMAP_DATA_DIR); empty when it does not exist.
std::filesystem::path dataDir();

}  // namespace instamap::test
