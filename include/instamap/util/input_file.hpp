#pragma once
/// Opening user-supplied input files with one-line errors that name the file
/// and say what is wrong with it ("file not found", "is a folder, not a file",
/// "cannot open file: Permission denied").
#include <filesystem>
#include <fstream>
#include <string>

namespace instamap::util {

/// Opens `file` for reading in binary mode; throws InputError.
std::ifstream openInputFile(const std::filesystem::path& file);
/// The whole file; throws InputError.
std::string readInputFile(const std::filesystem::path& file);
/// Removes a leading UTF-8 byte-order mark (editors on Windows write one).
void stripUtf8Bom(std::string& text);
/// Bytes left in `in` from its current position, or -1 when unknown.
long long remainingBytes(std::istream& in);

}  // namespace instamap::util
