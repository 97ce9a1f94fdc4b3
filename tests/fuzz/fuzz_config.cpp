// libFuzzer target: the --config file (parse, apply, validate).
#include "fuzz_support.hpp"
#include "instamap/core/error.hpp"
#include "instamap/pipeline/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = instamap::fuzz::writeInput("config.json", data, size);
  instamap::pipeline::MapperConfig cfg;
  try {
    instamap::pipeline::loadConfigFile(cfg, file);
    instamap::pipeline::validateConfig(cfg);  // what loaded must be valid
  } catch (const instamap::InputError&) {
  }
  return 0;
}
