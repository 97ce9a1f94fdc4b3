#pragma once
/// Base64 (RFC 4648, standard alphabet, '=' padding, no line breaks): how the
/// viewer page carries binary point data and images inside one HTML file.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace instamap::util {

/// Appends the encoding of `bytes` to `out`.
void appendBase64(std::string& out, const std::uint8_t* bytes, std::size_t size);
std::string base64(std::string_view bytes);

}  // namespace instamap::util
