#include <iostream>

#include "args.hpp"
#include "commands.hpp"
#include "instamap/io/sequence.hpp"
#include "instamap/synth/sequence_writer.hpp"

namespace instamap::cli {

int cmdDemo(const ArgList& argv) {
  std::string work = "instamap-demo";
  int frames = 300;
  Args a("demo", "Synthesise the built-in scene into a work folder and summarise it.\n"
                 "(Mapping and evaluation of the result join this command with 'instamap run'.)");
  a.option("--work", "DIR", "work folder", &work).option("--frames", "N", "number of frames", &frames);
  if (!a.parse(argv)) return 0;
  synth::SynthConfig cfg;
  cfg.frames = frames;
  const auto s = synth::writeSyntheticSequence(std::filesystem::path(work) / "synthetic", cfg);
  const auto seq = io::Sequence::open(s.dir);
  const auto first = seq.load(0);
  std::cout << "instamap demo\n"
            << "  sequence   " << seq.dir().string() << " (" << seq.size() << " frames, " << first.rgb.cols << "x"
            << first.rgb.rows << ", " << seq.listSource() << ")\n"
            << "  camera     fx " << seq.camera().K.fx << " fy " << seq.camera().K.fy << " cx " << seq.camera().K.cx
            << " cy " << seq.camera().K.cy << ", " << seq.camera().depth_units_per_metre << " units/m ("
            << seq.camera().source << ")\n"
            << "  objects    " << s.objects << " ground-truth instances, " << s.detections << " simulated detections\n"
            << "  synthesis  " << s.seconds << " s\n";
  return 0;
}

}  // namespace instamap::cli
