#pragma once
/// The map's instances: one class-probability vector per instance (not per
/// surfel), the running average of its masks' vectors,
/// P(l | I_1..t) = (1/t) sum_j p_j  (Hoang et al., Eq. for class fusion).
#include <string>
#include <vector>

namespace instamap::semantics {

struct InstanceRecord {
  int id = 0;
  std::vector<float> class_probs;  ///< average over observations
  int observations = 0;            ///< masks fused into it
  int first_frame = 0, last_frame = 0;
  int merged_into = 0;             ///< non-zero: merged into that instance (no surfels left)
};

class InstanceTable {
public:
  /// Fixes the class list (classes[0] = background) on first use; later
  /// calls must pass the same list. Returns false on a mismatch.
  bool setClasses(const std::vector<std::string>& classes);
  const std::vector<std::string>& classes() const { return classes_; }

  /// A new instance seen first at `frame` with this class vector; its id.
  int create(const std::vector<double>& class_probs, int frame);
  /// Averages one more observation into instance `id` (must exist).
  void observe(int id, const std::vector<double>& class_probs, int frame);

  /// Instance `from` is part of `into`: the class vectors are averaged
  /// weighted by observations, `from` keeps no observations.
  void merge(int into, int from);

  const InstanceRecord* find(int id) const;
  const std::vector<InstanceRecord>& records() const { return records_; }
  std::size_t size() const { return records_.size(); }
  /// Arg-max class of an instance (index into classes()).
  int argmaxClass(int id) const;

  /// Bytes of class probabilities stored (instances x classes x float).
  std::size_t classProbabilityBytes() const { return records_.size() * classes_.size() * sizeof(float); }

private:
  std::vector<std::string> classes_;
  std::vector<InstanceRecord> records_;  // id = index + 1
};

/// Running mean: the average of `count` values so far, with one more.
inline float runningMean(float mean, int count, double value) {
  return static_cast<float>((static_cast<double>(mean) * count + value) / (count + 1));
}

}  // namespace instamap::semantics
