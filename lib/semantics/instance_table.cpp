#include "instamap/semantics/instance_table.hpp"

#include <algorithm>
#include <stdexcept>

namespace instamap::semantics {

bool InstanceTable::setClasses(const std::vector<std::string>& classes) {
  if (classes_.empty()) {
    classes_ = classes;
    return true;
  }
  return classes_ == classes;
}

int InstanceTable::create(const std::vector<double>& class_probs, int frame) {
  if (class_probs.size() != classes_.size()) throw std::invalid_argument("InstanceTable: class vector length differs");
  InstanceRecord r;
  r.id = static_cast<int>(records_.size()) + 1;
  r.class_probs.assign(class_probs.begin(), class_probs.end());
  r.observations = 1;
  r.first_frame = r.last_frame = frame;
  records_.push_back(std::move(r));
  return records_.back().id;
}

void InstanceTable::observe(int id, const std::vector<double>& class_probs, int frame) {
  if (id < 1 || static_cast<std::size_t>(id) > records_.size()) throw std::invalid_argument("InstanceTable: no such instance");
  InstanceRecord& r = records_[static_cast<std::size_t>(id - 1)];
  if (class_probs.size() != r.class_probs.size()) throw std::invalid_argument("InstanceTable: class vector length differs");
  for (std::size_t c = 0; c < class_probs.size(); ++c) r.class_probs[c] = runningMean(r.class_probs[c], r.observations, class_probs[c]);
  ++r.observations;
  r.last_frame = frame;
}

void InstanceTable::merge(int into, int from) {
  if (into == from || !find(into) || !find(from)) throw std::invalid_argument("InstanceTable: bad merge");
  InstanceRecord& a = records_[static_cast<std::size_t>(into - 1)];
  InstanceRecord& b = records_[static_cast<std::size_t>(from - 1)];
  const double na = a.observations, nb = b.observations;
  if (na + nb > 0) {
    for (std::size_t c = 0; c < a.class_probs.size(); ++c)
      a.class_probs[c] = static_cast<float>((na * static_cast<double>(a.class_probs[c]) + nb * static_cast<double>(b.class_probs[c])) / (na + nb));
  }
  a.observations += b.observations;
  a.first_frame = std::min(a.first_frame, b.first_frame);
  a.last_frame = std::max(a.last_frame, b.last_frame);
  b.observations = 0;
  b.merged_into = into;
}

const InstanceRecord* InstanceTable::find(int id) const {
  if (id < 1 || static_cast<std::size_t>(id) > records_.size()) return nullptr;
  return &records_[static_cast<std::size_t>(id - 1)];
}

int InstanceTable::argmaxClass(int id) const {
  const InstanceRecord* r = find(id);
  if (!r || r->class_probs.empty()) return 0;
  return static_cast<int>(std::max_element(r->class_probs.begin(), r->class_probs.end()) - r->class_probs.begin());
}

}  // namespace instamap::semantics
