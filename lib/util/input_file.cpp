#include "instamap/util/input_file.hpp"

#include <cerrno>
#include <cstring>
#include <sstream>

#include "instamap/core/error.hpp"

namespace fs = std::filesystem;

namespace instamap::util {

std::ifstream openInputFile(const fs::path& file) {
  std::error_code ec;
  const fs::file_status st = fs::status(file, ec);
  if (!fs::exists(st)) throw InputError(file, "file not found");
  if (fs::is_directory(st)) throw InputError(file, "is a folder, not a file");
  errno = 0;
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file, std::string("cannot open file") + (errno ? ": " + std::string(std::strerror(errno)) : ""));
  return in;
}

std::string readInputFile(const fs::path& file) {
  std::ifstream in = openInputFile(file);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(file, "read error");
  return ss.str();
}

void stripUtf8Bom(std::string& text) {
  if (text.size() >= 3 && text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);
}

long long remainingBytes(std::istream& in) {
  const std::streampos here = in.tellg();
  if (here < 0) return -1;
  in.seekg(0, std::ios::end);
  const std::streampos end = in.tellg();
  in.seekg(here);
  if (end < 0) return -1;
  return static_cast<long long>(end - here);
}

}  // namespace instamap::util
