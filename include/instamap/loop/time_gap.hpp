#pragma once
/// Gaps in a stream's timestamps: a frame that follows the previous one by
/// many times the stream's usual interval was preceded by missing frames (a
/// covered lens, a dropped second of a recording). The camera may then be
/// anywhere: such a frame is relocalised, not tracked from the
/// constant-velocity guess (a wrong local minimum near the guess can look
/// like a tracked frame).
#include <cstddef>
#include <deque>
#include <optional>

namespace instamap::loop {

class TimeGapDetector {
public:
  /// max_ratio: a frame is after a gap when its interval exceeds this many
  /// times the median of the last `history` intervals (0 = never), [0, 1e6];
  /// history in [3, 10000]; the test needs 3 intervals first.
  TimeGapDetector(double max_ratio, std::size_t history) : max_ratio_(max_ratio), history_(history) {}

  /// Takes the frame's timestamp (seconds); returns the interval since the
  /// previous frame when it is a gap, else nothing. Timestamps that do not
  /// increase say nothing (and do not enter the median); every other
  /// interval does, gaps included (a lasting change of frame rate becomes
  /// the usual interval).
  std::optional<double> observe(double timestamp);

  /// The median of the recent intervals (0 before any).
  double usualInterval() const;

private:
  double max_ratio_;
  std::size_t history_;
  std::optional<double> last_;
  std::deque<double> intervals_;
};

}  // namespace instamap::loop
