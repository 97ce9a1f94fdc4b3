// libFuzzer target: TUM lists and trajectories, and a sequence folder whose
// associations.txt (or rgb.txt + depth.txt) is the input.
#include <filesystem>

#include "fuzz_support.hpp"
#include "instamap/core/error.hpp"
#include "instamap/io/sequence.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "instamap/io/tum_list.hpp"

namespace fs = std::filesystem;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = instamap::fuzz::writeInput("list.txt", data, size);
  try {
    (void)instamap::io::readList(file, 1);
  } catch (const instamap::InputError&) {
  }
  try {
    for (const auto& p : instamap::io::readTrajectory(file))
      if (!p.pose.matrix().allFinite()) __builtin_trap();
  } catch (const instamap::InputError&) {
  }
  // The same bytes as associations.txt, then as rgb.txt and depth.txt.
  const fs::path seq = instamap::fuzz::scratch() / "seq";
  fs::create_directories(seq);
  fs::remove(seq / "associations.txt");
  instamap::fuzz::copyFile(file, seq / "rgb.txt");
  instamap::fuzz::copyFile(file, seq / "depth.txt");
  try {
    const auto s = instamap::io::Sequence::open(seq);
    if (s.size() == 0) __builtin_trap();
  } catch (const instamap::InputError&) {
  }
  instamap::fuzz::copyFile(file, seq / "associations.txt");
  try {
    const auto s = instamap::io::Sequence::open(seq);
    for (std::size_t i = 1; i < s.size(); ++i)
      if (!(s.info(i).timestamp > s.info(i - 1).timestamp)) __builtin_trap();
  } catch (const instamap::InputError&) {
  }
  return 0;
}
