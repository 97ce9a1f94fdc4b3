#include "instamap/loop/time_gap.hpp"

#include <algorithm>
#include <vector>

namespace instamap::loop {

double TimeGapDetector::usualInterval() const {
  if (intervals_.empty()) return 0.0;
  std::vector<double> v(intervals_.begin(), intervals_.end());
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

std::optional<double> TimeGapDetector::observe(double timestamp) {
  const std::optional<double> last = last_;
  last_ = timestamp;
  if (!last) return std::nullopt;
  const double dt = timestamp - *last;
  if (!(dt > 0.0)) return std::nullopt;  // repeated or reordered stamps say nothing about a gap
  const bool gap = max_ratio_ > 0.0 && intervals_.size() >= 3 && dt > max_ratio_ * usualInterval();
  // Gaps enter the median too: a lasting change of frame rate becomes the
  // usual interval after about half the history.
  intervals_.push_back(dt);
  if (intervals_.size() > history_) intervals_.pop_front();
  return gap ? std::optional<double>(dt) : std::nullopt;
}

}  // namespace instamap::loop
