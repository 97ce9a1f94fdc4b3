#pragma once
/// Data association of detected masks with map instances (Hoang et al.,
/// Sec. "Fusion and Segmentation Improvement"): a mask M joins the instance o
/// whose rendered mask M^_o maximises U(M, M^_o) = |M ∩ M^_o| / |M^_o| when
/// U exceeds a threshold; otherwise it starts a new instance. Two masks of
/// one frame never share an instance: conflicts go to the larger U.
#include <cstdint>
#include <map>
#include <vector>

#include <opencv2/core.hpp>

namespace instamap::semantics {

/// Pixel counts of one frame: |M^_o| per rendered instance and |M ∩ M^_o|
/// per (mask, instance).
struct OverlapCounts {
  std::map<int, std::size_t> rendered;                 ///< instance id -> |M^_o|
  std::vector<std::map<int, std::size_t>> intersection;  ///< per mask: id -> |M ∩ M^_o|
};

/// U(M, M^) = |M ∩ M^| / |M^| (0 when M^ is empty).
inline double overlapRatio(std::size_t intersection, std::size_t rendered) {
  return rendered == 0 ? 0.0 : static_cast<double>(intersection) / static_cast<double>(rendered);
}

/// Counts overlaps of binary masks (CV_8UC1, non-zero = in M) with a rendered
/// instance-label map (CV_32S, 0 = no instance). All images the same size.
OverlapCounts countOverlaps(const std::vector<cv::Mat>& masks, const cv::Mat& rendered_instances);

/// Per mask: the instance id it joins, or 0 for "new instance". Candidates
/// with U > threshold are taken in decreasing U, one-to-one (ties: lower id).
std::vector<int> associateMasks(const OverlapCounts& counts, double threshold);

/// What association knows of one (mask, instance) pair beyond the rendered
/// overlap: E, the share of the mask explained by the instance's 3D
/// footprint at a consistent depth (instance_extent.hpp), and whether the
/// mask's and the instance's arg-max classes agree.
struct ExtentEvidence {
  std::vector<std::map<int, double>> explained;  ///< per mask: id -> E
  std::vector<std::map<int, bool>> same_class;   ///< per mask: id -> classes agree
};

/// Association that holds over a whole sequence (issue 10). A pair is a
/// candidate when the paper's U > u_threshold, or when E > e_threshold and the
/// classes agree (the far side of a known object, first seen). Candidates are
/// taken one-to-one in decreasing E (then U): the instance that explains most
/// of the detection wins, so a small fragment whose few rendered pixels lie
/// inside a large detection (U = 1) does not capture it.
std::vector<int> associateMasksWithExtent(const OverlapCounts& counts, const ExtentEvidence& extent, double u_threshold,
                                          double e_threshold);

}  // namespace instamap::semantics
