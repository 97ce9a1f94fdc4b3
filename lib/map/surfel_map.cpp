#include "instamap/map/surfel_map.hpp"

#include <algorithm>
#include <cmath>

namespace instamap::map {

namespace {
constexpr std::int64_t kBias = 1 << 20;  // cells from -2^20 to 2^20 per axis
}

CellKey cellKey(const Eigen::Vector3i& c) {
  return ((static_cast<std::int64_t>(c.x()) + kBias) << 42) | ((static_cast<std::int64_t>(c.y()) + kBias) << 21) |
         (static_cast<std::int64_t>(c.z()) + kBias);
}

Eigen::Vector3i cellCoords(CellKey k) {
  const std::int64_t mask = (std::int64_t{1} << 21) - 1;
  return {static_cast<int>(((k >> 42) & mask) - kBias), static_cast<int>(((k >> 21) & mask) - kBias),
          static_cast<int>((k & mask) - kBias)};
}

namespace {
/// floor() without a libm call (the baseline x86-64 target has no round instruction).
inline int floorToInt(float x) {
  const int i = static_cast<int>(x);
  return x < static_cast<float>(i) ? i - 1 : i;
}
}  // namespace

CellKey cellOf(const Eigen::Vector3f& p, float cell_size) {
  const float inv = 1.0f / cell_size;
  return cellKey({floorToInt(p.x() * inv), floorToInt(p.y() * inv), floorToInt(p.z() * inv)});
}

SurfelMap::SurfelMap(const MapConfig& config)
    : config_(config), stable_(static_cast<float>(config.stable_confidence)),
      object_p_(static_cast<float>(config.object_probability)) {}

std::int64_t SurfelMap::add(const Surfel& s) {
  if (alive_count_ >= config_.capacity) {
    ++dropped_;
    return -1;
  }
  std::uint32_t i;
  if (!free_.empty()) {
    i = free_.back();
    free_.pop_back();
  } else {
    i = static_cast<std::uint32_t>(position.size());
    position.emplace_back();
    normal.emplace_back();
    colour.emplace_back();
    confidence.push_back(0);
    radius.push_back(0);
    p_object.push_back(0);
    init_time.push_back(0);
    last_update.push_back(0);
    instance.push_back(0);
    observations.push_back(0);
    refine_count.push_back(0);
    refine_frames.push_back(0);
    label_votes.push_back(0);
    alive.push_back(0);
    cell_.push_back(0);
    slot_in_cell_.push_back(0);
  }
  position[i] = s.position;
  normal[i] = s.normal;
  colour[i] = s.colour;
  confidence[i] = s.confidence;
  radius[i] = s.radius;
  p_object[i] = s.p_object;
  init_time[i] = s.init_time;
  last_update[i] = s.last_update;
  instance[i] = s.instance;
  observations[i] = s.observations;
  refine_count[i] = s.refine_count;
  refine_frames[i] = s.refine_frames;
  label_votes[i] = s.label_votes;
  alive[i] = 1;
  const CellKey key = cellOf(s.position, static_cast<float>(config_.cell_size));
  auto& list = cells_[key];
  cell_[i] = key;
  slot_in_cell_[i] = static_cast<std::uint32_t>(list.size());
  list.push_back(i);
  unstable_due_[s.last_update + config_.unstable_timeout].push_back(i);
  ++alive_count_;
  return i;
}

void SurfelMap::unlinkFromCell(std::size_t i) {
  auto it = cells_.find(cell_[i]);
  auto& list = it->second;
  const std::uint32_t pos = slot_in_cell_[i];
  const std::uint32_t last = list.back();
  list[pos] = last;
  slot_in_cell_[last] = pos;
  list.pop_back();
  if (list.empty()) cells_.erase(it);
}

void SurfelMap::remove(std::size_t i) {
  if (!alive[i]) return;
  unlinkFromCell(i);
  alive[i] = 0;
  free_.push_back(static_cast<std::uint32_t>(i));
  --alive_count_;
}

bool SurfelMap::leftItsCell(std::size_t i) const {
  return cellOf(position[i], static_cast<float>(config_.cell_size)) != cell_[i];
}

void SurfelMap::moved(std::size_t i) {
  const CellKey key = cellOf(position[i], static_cast<float>(config_.cell_size));
  if (key == cell_[i]) return;
  unlinkFromCell(i);
  auto& list = cells_[key];
  cell_[i] = key;
  slot_in_cell_[i] = static_cast<std::uint32_t>(list.size());
  list.push_back(static_cast<std::uint32_t>(i));
}

Surfel SurfelMap::get(std::size_t i) const {
  Surfel s;
  s.position = position[i];
  s.normal = normal[i];
  s.colour = colour[i];
  s.confidence = confidence[i];
  s.radius = radius[i];
  s.init_time = init_time[i];
  s.last_update = last_update[i];
  s.instance = instance[i];
  s.p_object = p_object[i];
  s.observations = observations[i];
  s.refine_count = refine_count[i];
  s.refine_frames = refine_frames[i];
  s.label_votes = label_votes[i];
  return s;
}

void SurfelMap::collectInBox(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi,
                             std::vector<std::uint32_t>& out) const {
  const float cs = static_cast<float>(config_.cell_size);
  const Eigen::Vector3i a = (lo / cs).array().floor().cast<int>(), b = (hi / cs).array().floor().cast<int>();
  const long long span = static_cast<long long>(b.x() - a.x() + 1) * (b.y() - a.y() + 1) * (b.z() - a.z() + 1);
  if (span > static_cast<long long>(cells_.size())) {
    // Fewer cells exist than the box spans: test the existing ones.
    for (const auto& [key, list] : cells_) {
      const Eigen::Vector3i c = cellCoords(key);
      if ((c.array() >= a.array()).all() && (c.array() <= b.array()).all()) out.insert(out.end(), list.begin(), list.end());
    }
    return;
  }
  for (int x = a.x(); x <= b.x(); ++x)
    for (int y = a.y(); y <= b.y(); ++y)
      for (int z = a.z(); z <= b.z(); ++z) {
        const auto it = cells_.find(cellKey({x, y, z}));
        if (it != cells_.end()) out.insert(out.end(), it->second.begin(), it->second.end());
      }
}

void SurfelMap::markInPlanes(const std::vector<Eigen::Vector4f>& planes, std::uint64_t* bits, std::size_t first_bucket,
                             std::size_t last_bucket) const {
  const float cs = static_cast<float>(config_.cell_size);
  const float cell_radius = 0.8660254f * cs;  // half the cell's diagonal
  for (std::size_t b = first_bucket; b < std::min(last_bucket, cells_.bucket_count()); ++b) {
    for (auto it = cells_.begin(b); it != cells_.end(b); ++it) {
      const Eigen::Vector3f centre = (cellCoords(it->first).cast<float>().array() + 0.5f).matrix() * cs;
      bool inside = true;
      for (const auto& pl : planes) {
        if (pl.head<3>().dot(centre) + pl.w() < -cell_radius) {
          inside = false;
          break;
        }
      }
      if (!inside) continue;
      for (const std::uint32_t i : it->second) bits[i >> 6] |= std::uint64_t{1} << (i & 63);
    }
  }
}

std::size_t SurfelMap::removeStaleUnstable(int now) {
  std::size_t removed = 0;
  while (!unstable_due_.empty() && unstable_due_.begin()->first <= now) {
    std::vector<std::uint32_t> due = std::move(unstable_due_.begin()->second);
    unstable_due_.erase(unstable_due_.begin());
    std::sort(due.begin(), due.end());
    for (const std::uint32_t i : due) {
      // A reused slot is judged on its current surfel's own times.
      if (!alive[i] || isStable(i)) continue;
      if (now - last_update[i] >= config_.unstable_timeout) {
        remove(i);
        ++removed;
      } else {
        // Due after now: never a bucket this call still takes.
        unstable_due_[last_update[i] + config_.unstable_timeout].push_back(i);
      }
    }
  }
  return removed;
}

std::size_t SurfelMap::relabelInstance(std::int32_t from, std::int32_t into) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < slots(); ++i) {
    if (alive[i] && instance[i] == from) {
      instance[i] = into;
      ++n;
    }
  }
  return n;
}

}  // namespace instamap::map
