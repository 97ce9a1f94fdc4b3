#pragma once
/// Label islands (issue 10): a bleeding mask labels a few stable background
/// surfels around its object (a table top next to a cup) whose averaged p_o
/// ends just above the object threshold. Such surfels lie apart from their
/// instance's surface, a handful at a time. An object is one connected
/// surface in the map, so the labels of an instance's small connected
/// pieces are dropped: stable object surfels are linked when their discs
/// touch (centres at most `link_factor` times the sum of their radii apart),
/// and a piece smaller than `min_fraction` of its instance's largest piece
/// loses its label (it is background until the masks label it again). Runs
/// every `interval` frames and before the outputs are read (Mapper::flush).
#include <cstdint>
#include <vector>

#include "instamap/map/surfel_map.hpp"

namespace instamap::semantics {

struct LabelIslandConfig {
  bool enabled = true;         ///< false: every labelled surfel keeps its label (ablation)
  int interval = 30;           ///< frames between passes (1..1000)
  double link_factor = 1.0;    ///< surfels i, j are neighbours when |p_i - p_j| <= this * (r_i + r_j) (0.5..4)
  double min_fraction = 0.02;  ///< pieces with fewer surfels than this times the instance's largest are islands (0..1)
};

struct LabelIslandStats {
  std::size_t surfels = 0;   ///< stable object surfels considered
  std::size_t pieces = 0;    ///< connected pieces over all instances
  std::size_t islands = 0;   ///< pieces whose labels were dropped
  std::size_t cleared = 0;   ///< surfels whose labels were dropped
};

/// Whether two surfels' discs touch: centres at most link_factor (r_a + r_b) apart.
inline bool discsTouch(const Eigen::Vector3f& a, float ra, const Eigen::Vector3f& b, float rb, float link_factor) {
  const float reach = link_factor * (ra + rb);
  return (a - b).squaredNorm() <= reach * reach;
}

/// Whether a piece of `piece_size` surfels is an island of an instance whose
/// largest piece has `largest` surfels.
inline bool isIsland(std::size_t piece_size, std::size_t largest, double min_fraction) {
  return static_cast<double>(piece_size) < min_fraction * static_cast<double>(largest);
}

/// Per considered surfel (stable, SurfelMap::objectInstance != 0), in slot
/// order: the id of its connected piece (same instance, discs touching),
/// numbered from 0. Surfels not considered get -1. `pieces` receives the
/// number of pieces.
std::vector<std::int32_t> labelPieces(const map::SurfelMap& map, float link_factor, std::size_t& pieces);

/// Drops the labels of every island (instance = 0, label votes and refinement
/// state reset) and says what it did. Does nothing when disabled.
LabelIslandStats clearLabelIslands(map::SurfelMap& map, const LabelIslandConfig& config);

}  // namespace instamap::semantics
