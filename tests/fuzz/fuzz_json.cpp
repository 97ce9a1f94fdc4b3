// libFuzzer target: the JSON parser and writer. A parsed document must dump
// and parse back to the same text (the writer is the parser's inverse).
#include <stdexcept>
#include <string>

#include "instamap/util/json.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  instamap::json::Value v;
  try {
    v = instamap::json::parse(text);
  } catch (const std::runtime_error&) {
    return 0;  // rejected with a message: fine
  }
  const std::string once = v.dump(-1);
  const std::string twice = instamap::json::parse(once).dump(-1);
  if (once != twice) __builtin_trap();
  return 0;
}
