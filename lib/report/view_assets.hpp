#pragma once
// Internal: the files the viewer page is assembled from, compiled into the
// library (cmake/EmbedAssets.cmake generates view_assets.cpp at build time from
// lib/report/assets and Debian's libjs-three), so that an installed instamap
// needs neither the source tree nor libjs-three at run time.
#include <string>

namespace instamap::report::detail {

/// The content of an embedded file ("view.html", "view.css", "view.js",
/// "three.min.js", "OrbitControls.js"); throws std::logic_error for another name.
std::string embeddedAsset(const std::string& name);

}  // namespace instamap::report::detail
