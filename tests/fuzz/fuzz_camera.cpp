// libFuzzer target: camera.txt and the --intrinsics flag.
#include <filesystem>
#include <string>

#include "fuzz_support.hpp"
#include "instamap/core/error.hpp"
#include "instamap/io/camera_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto dir = instamap::fuzz::scratch() / "cam";
  std::filesystem::create_directories(dir);
  instamap::fuzz::writeInput("cam/camera.txt", data, size);
  try {
    const auto cam = instamap::io::resolveCamera(dir, {});
    if (!(cam.K.fx > 0 && cam.K.fy > 0 && cam.depth_units_per_metre > 0)) __builtin_trap();
  } catch (const instamap::InputError&) {
  }
  try {
    const auto K = instamap::io::parseIntrinsicsFlag(std::string(reinterpret_cast<const char*>(data), size));
    if (!(K.fx > 0 && K.fy > 0)) __builtin_trap();
  } catch (const instamap::InputError&) {
  }
  return 0;
}
