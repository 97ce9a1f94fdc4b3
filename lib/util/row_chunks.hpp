#pragma once

namespace instamap::util {

/// Image rows per chunk of the parallel row loops (`schedule(static,
/// kRowChunk)`): the threads take chunks in turn down the image, so a band of
/// empty or busy rows (sky, a near table) is split among them instead of
/// falling to one thread; still a fixed split for a fixed thread count, so
/// reductions stay deterministic.
constexpr int kRowChunk = 8;

}  // namespace instamap::util
