#include "instamap/io/image_file.hpp"

#include <opencv2/imgcodecs.hpp>

#include "instamap/core/error.hpp"
#include "instamap/util/atomic_file.hpp"

namespace fs = std::filesystem;

namespace instamap::io {

void writeImage(const fs::path& file, const cv::Mat& image, const std::vector<int>& params) {
  std::vector<unsigned char> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(file.extension().string(), image, bytes, params);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) throw InputError(file, "cannot encode the image (unsupported extension or pixel type)");
  util::writeFileAtomically(file, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

cv::Mat readImage(const fs::path& file, int flags, const std::string& what) {
  std::error_code ec;
  const auto st = fs::status(file, ec);
  if (!fs::exists(st)) throw InputError(file, what + " not found");
  if (fs::is_directory(st)) throw InputError(file, "is a folder, not " + what);
  cv::Mat img;
  try {
    img = cv::imread(file.string(), flags);
  } catch (const cv::Exception&) {
    img.release();
  }
  if (img.empty()) throw InputError(file, "cannot decode " + what + " (corrupt or not an image)");
  return img;
}

}  // namespace instamap::io
