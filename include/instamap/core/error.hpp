#pragma once
/// Errors raised at the library's boundaries (I/O, configuration, CLI input).
/// Hot loops never throw; everything that reads user data reports through
/// InputError, whose message is one line naming the file and the problem.
#include <filesystem>
#include <stdexcept>
#include <string>

namespace instamap {

class InputError : public std::runtime_error {
public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
  /// "<file>: <problem>"
  InputError(const std::filesystem::path& file, const std::string& problem)
      : std::runtime_error(file.string() + ": " + problem) {}
  /// "<file>:<line>: <problem>"
  InputError(const std::filesystem::path& file, std::size_t line, const std::string& problem)
      : std::runtime_error(file.string() + ":" + std::to_string(line) + ": " + problem) {}
};

}  // namespace instamap
