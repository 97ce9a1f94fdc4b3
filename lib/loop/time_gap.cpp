#include "instamap/loop/time_gap.hpp"

#include <algorithm>
#include <vector>

#include "../util/median.hpp"

namespace instamap::loop {

double TimeGapDetector::usualInterval() const {
  return util::median(std::vector<double>(intervals_.begin(), intervals_.end()));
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
