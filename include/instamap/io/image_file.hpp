#pragma once
/// Image files: written atomically (complete or absent, errors name the file),
/// read with one-line errors naming the file.
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace instamap::io {

/// Encodes by the file's extension (.png, .jpg) and writes through
/// util::AtomicFile; throws InputError naming the file.
void writeImage(const std::filesystem::path& file, const cv::Mat& image, const std::vector<int>& params = {});
/// cv::imread with checks: "<file>: <what> not found", "cannot decode <what>".
cv::Mat readImage(const std::filesystem::path& file, int flags, const std::string& what = "image");

}  // namespace instamap::io
