// A downstream program using only instamap's installed headers and library:
// the usage shown in the README (open a sequence, map it, evaluate it).
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include <instamap/eval/trajectory_metrics.hpp>
#include <instamap/io/sequence.hpp>
#include <instamap/io/trajectory_io.hpp>
#include <instamap/pipeline/mapper.hpp>
#include <instamap/synth/sequence_writer.hpp>

int main(int argc, char** argv) {
  const std::filesystem::path dir = argc > 1 ? argv[1] : "consumer-seq";
  instamap::synth::SynthConfig sc;
  sc.frames = 8;
  sc.width = 160;
  sc.height = 120;
  instamap::synth::writeSyntheticSequence(dir, sc);

  auto seq = instamap::io::Sequence::open(dir);
  instamap::pipeline::MapperConfig cfg;
  auto first = seq.load(0);
  instamap::pipeline::Mapper mapper(cfg, seq.camera(), first.rgb.cols, first.rgb.rows,
                                    std::make_unique<instamap::tracking::ConstantRgbWeight>(cfg.pipeline.rgb_weight));
  instamap::io::FrameStream frames(seq, 0, seq.size());
  instamap::Trajectory est;
  while (auto f = frames.next()) {
    const auto r = mapper.process(f->rgb, f->depth);
    est.push_back({f->info.timestamp, r.pose});
  }
  const auto ate = instamap::eval::computeAte(instamap::io::readTrajectory(dir / "groundtruth.txt"), est);
  std::cout << "consumer ok: " << est.size() << " frames, ATE " << std::fixed << ate.rmse << " m, "
            << mapper.map().size() << " surfels\n";
  return ate.rmse < 0.01 ? EXIT_SUCCESS : EXIT_FAILURE;
}
