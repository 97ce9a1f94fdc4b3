#include "instamap/tracking/rgb_weight.hpp"

#include <sstream>

namespace instamap::tracking {

std::string ConstantRgbWeight::describe() const {
  std::ostringstream s;
  s << "const:" << w_;
  return s.str();
}

std::string PredictedRgbWeight::describe() const {
  std::ostringstream s;
  s << "predictions (w_max " << w_max_ << ", fallback " << fallback_ << ")";
  return s.str();
}

}  // namespace instamap::tracking
