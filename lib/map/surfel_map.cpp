#include "instamap/map/surfel_map.hpp"

#include "../util/radix_sort.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <new>
#include <type_traits>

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
      object_p_(static_cast<float>(config.object_probability)) {
  if (config_.preallocate) reserveSlots(config_.capacity);
}

void SurfelMap::reserveSlots(std::size_t n) {
  const auto arrays = [this](const auto& f) {
    f(position, normal, colour, confidence, radius, p_object, init_time, last_update, instance, observations,
      refine_count, refine_frames, label_votes, alive, cell_, slot_in_cell_);
  };
  try {
    arrays([n](auto&... v) { (v.reserve(n), ...); });
  } catch (const std::bad_alloc&) {
    // No address space for that many (a small 32-bit or strictly
    // overcommitting system): the arrays grow as they are needed instead.
    arrays([](auto&... v) { (std::decay_t<decltype(v)>().swap(v), ...); });
  }
}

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
  writeValues(i, s);
  fileNew(i, cellOf(s.position, static_cast<float>(config_.cell_size)), s.last_update + unstableTimeout(s.observations));
  ++alive_count_;
  return i;
}

std::size_t SurfelMap::add(const std::vector<Surfel>& batch) {
  constexpr std::size_t kAhead = 8;
  std::size_t added = 0;
  for (const Surfel& s : batch) {
    if (free_.size() > kAhead) {
      const std::size_t j = free_[free_.size() - 1 - kAhead];  // the slot of the add kAhead from now
      __builtin_prefetch(&position[j], 1);
      __builtin_prefetch(&normal[j], 1);
      __builtin_prefetch(&colour[j], 1);
      __builtin_prefetch(&confidence[j], 1);
      __builtin_prefetch(&radius[j], 1);
      __builtin_prefetch(&p_object[j], 1);
      __builtin_prefetch(&init_time[j], 1);
      __builtin_prefetch(&last_update[j], 1);
      __builtin_prefetch(&instance[j], 1);
      __builtin_prefetch(&observations[j], 1);
      __builtin_prefetch(&refine_count[j], 1);
      __builtin_prefetch(&refine_frames[j], 1);
      __builtin_prefetch(&label_votes[j], 1);
      __builtin_prefetch(&alive[j], 1);
      __builtin_prefetch(&cell_[j], 1);
      __builtin_prefetch(&slot_in_cell_[j], 1);
    }
    added += add(s) >= 0;
  }
  return added;
}

std::size_t SurfelMap::addRows(const std::vector<std::vector<Surfel>>& rows) {
  std::size_t total = 0;
  for (const auto& row : rows) total += row.size();
  // What add() one by one would do: the first surfels up to the capacity,
  // each taking the top of the free list, then new slots at the end.
  const std::size_t n = std::min(total, config_.capacity > alive_count_ ? config_.capacity - alive_count_ : 0);
  dropped_ += total - n;
  std::vector<std::uint32_t>& slot = add_slots_;
  slot.resize(n);
  std::size_t k = 0;
  for (; k < n && !free_.empty(); ++k) {
    slot[k] = free_.back();
    free_.pop_back();
  }
  if (k < n) {
    const std::size_t first = slots(), grow = n - k;
    for (std::size_t j = 0; j < grow; ++j) slot[k + j] = static_cast<std::uint32_t>(first + j);
    const std::size_t size = first + grow;
    position.resize(size);
    normal.resize(size);
    colour.resize(size);
    confidence.resize(size);
    radius.resize(size);
    p_object.resize(size);
    init_time.resize(size);
    last_update.resize(size);
    instance.resize(size);
    observations.resize(size);
    refine_count.resize(size);
    refine_frames.resize(size);
    label_votes.resize(size);
    alive.resize(size);
    cell_.resize(size);
    slot_in_cell_.resize(size);
  }
  // The values in parallel (each slot is written once), then the spatial
  // index and the unstable queue in order, as add() files them.
  std::vector<std::size_t>& start = add_row_start_;
  start.resize(rows.size() + 1);
  start[0] = 0;
  for (std::size_t r = 0; r < rows.size(); ++r) start[r + 1] = start[r] + rows[r].size();
  std::vector<CellKey>& key = add_keys_;
  key.resize(n);
  const auto cell_size = static_cast<float>(config_.cell_size);
#pragma omp parallel for schedule(dynamic, 16)
  for (long r = 0; r < static_cast<long>(rows.size()); ++r) {
    const std::vector<Surfel>& row = rows[static_cast<std::size_t>(r)];
    for (std::size_t j = 0, g = start[static_cast<std::size_t>(r)]; j < row.size() && g < n; ++j, ++g) {
      const Surfel& s = row[j];
      writeValues(slot[g], s);
      key[g] = cellOf(s.position, cell_size);
    }
  }
  constexpr std::size_t kAhead = 8;
  std::size_t g = 0;
  for (const auto& row : rows) {
    for (std::size_t j = 0; j < row.size() && g < n; ++j, ++g) {
      if (g + kAhead < n) {
        __builtin_prefetch(&cell_[slot[g + kAhead]], 1);
        __builtin_prefetch(&slot_in_cell_[slot[g + kAhead]], 1);
      }
      fileNew(slot[g], key[g], row[j].last_update + unstableTimeout(row[j].observations));
    }
  }
  alive_count_ += n;
  return n;
}

void SurfelMap::writeValues(std::uint32_t i, const Surfel& s) {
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
}

void SurfelMap::fileNew(std::uint32_t i, CellKey key, std::int32_t due) {
  AddCache& c = add_cache_;
  if (!c.list || c.key != key) {
    c.list = &cells_[key];
    c.key = key;
  }
  auto& list = *c.list;
  cell_[i] = key;
  slot_in_cell_[i] = static_cast<std::uint32_t>(list.size());
  list.push_back(i);
  if (!c.due || c.due_time != due) {
    c.due = &unstable_due_[due];
    c.due_time = due;
  }
  c.due->push_back(i);
}

void SurfelMap::unlinkFromCell(std::size_t i) {
  auto it = cells_.find(cell_[i]);
  auto& list = it->second;
  const std::uint32_t pos = slot_in_cell_[i];
  const std::uint32_t last = list.back();
  list[pos] = last;
  slot_in_cell_[last] = pos;
  list.pop_back();
  if (list.empty()) {
    if (add_cache_.list == &list) add_cache_.list = nullptr;
    cells_.erase(it);
  }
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

namespace {

/// Spreads the low 21 bits of x to every third bit (Morton interleaving).
std::uint64_t spreadBits3(std::uint64_t x) {
  x &= 0x1FFFFF;
  x = (x | x << 32) & 0x1F00000000FFFFull;
  x = (x | x << 16) & 0x1F0000FF0000FFull;
  x = (x | x << 8) & 0x100F00F00F00F00Full;
  x = (x | x << 4) & 0x10C30C30C30C30C3ull;
  x = (x | x << 2) & 0x1249249249249249ull;
  return x;
}

}  // namespace

std::uint64_t mortonCode(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  return spreadBits3(x) | spreadBits3(y) << 1 | spreadBits3(z) << 2;
}

namespace {

/// The layouts' order of cells: Morton code of the cell's biased coordinates.
std::uint64_t cellMorton(const Eigen::Vector3i& c) {
  const auto u = [](int v) { return static_cast<std::uint32_t>(v + kBias); };
  return mortonCode(u(c.x()), u(c.y()), u(c.z()));
}

/// The layouts' order inside a cell: Morton code of the 1/8-cell block that
/// p lies in, for the cell at `origin` (scale = 8 / cell size).
std::uint32_t blockMorton(const Eigen::Vector3f& p, const Eigen::Vector3f& origin, float scale) {
  const Eigen::Vector3f q = (p - origin) * scale;
  const auto g = [](float v) { return static_cast<std::uint32_t>(v > 0.0f ? std::min(v, 7.0f) : 0.0f); };
  return static_cast<std::uint32_t>(mortonCode(g(q.x()), g(q.y()), g(q.z())));
}

}  // namespace

void SurfelMap::reorder(std::vector<std::int64_t>* mapping) {
  const std::size_t n_slots = slots();
  // Cells in Morton order of their (biased) coordinates.
  struct Cell {
    std::uint64_t morton;
    CellKey key;
    std::vector<std::uint32_t>* list;
  };
  std::vector<Cell> cells;
  cells.reserve(cells_.size());
  for (auto& [key, list] : cells_) {
    cells.push_back({cellMorton(cellCoords(key)), key, &list});
  }
  std::sort(cells.begin(), cells.end(), [](const Cell& a, const Cell& b) { return a.morton < b.morton; });
  std::unordered_map<CellKey, std::uint32_t> rank;
  rank.reserve(cells.size());
  std::vector<std::size_t> start(cells.size() + 1, 0);
  for (std::size_t c = 0; c < cells.size(); ++c) {
    rank.emplace(cells[c].key, static_cast<std::uint32_t>(c));
    start[c + 1] = start[c] + cells[c].list->size();
  }
  const std::size_t n = start.back(), n_cells = cells.size();
  ReorderScratch& sc = reorder_scratch_;
  const auto reserve = [](auto& v, std::size_t size) {
    if (v.capacity() < size) v.reserve(size + size / 4);  // room to grow before the next reorder
  };
  // First the live slots by cell, in slot order inside a cell: a counting
  // sort over fixed chunks of slots (the same result for any thread count),
  // reading the slots' cells in order. new_of_old holds each slot's cell
  // rank meanwhile.
  std::vector<std::uint32_t>& old_of_new = sc.old_of_new;
  std::vector<std::uint32_t>& new_of_old = sc.new_of_old;
  reserve(old_of_new, n);
  old_of_new.resize(n);
  reserve(new_of_old, n_slots);
  new_of_old.resize(n_slots);
  constexpr long kChunks = 16;
  const std::size_t chunk = (n_slots + kChunks - 1) / kChunks;
  std::vector<std::size_t> count(static_cast<std::size_t>(kChunks) * n_cells, 0);
#pragma omp parallel for schedule(static)
  for (long k = 0; k < kChunks; ++k) {
    std::size_t* cnt = count.data() + static_cast<std::size_t>(k) * n_cells;
    CellKey last_key = 0;
    std::uint32_t last_rank = kDeadSlot;
    for (std::size_t i = static_cast<std::size_t>(k) * chunk; i < std::min(n_slots, (static_cast<std::size_t>(k) + 1) * chunk); ++i) {
      if (!alive[i]) {
        new_of_old[i] = kDeadSlot;
        continue;
      }
      if (last_rank == kDeadSlot || cell_[i] != last_key) {
        last_key = cell_[i];
        last_rank = rank.at(last_key);
      }
      new_of_old[i] = last_rank;
      ++cnt[last_rank];
    }
  }
  for (std::size_t c = 0; c < n_cells; ++c) {
    std::size_t at = start[c];
    for (long k = 0; k < kChunks; ++k) {
      std::size_t& cnt = count[static_cast<std::size_t>(k) * n_cells + c];
      const std::size_t here = cnt;
      cnt = at;  // now this chunk's first place in the cell's run
      at += here;
    }
  }
#pragma omp parallel for schedule(static)
  for (long k = 0; k < kChunks; ++k) {
    std::size_t* next = count.data() + static_cast<std::size_t>(k) * n_cells;
    for (std::size_t i = static_cast<std::size_t>(k) * chunk; i < std::min(n_slots, (static_cast<std::size_t>(k) + 1) * chunk); ++i) {
      if (new_of_old[i] != kDeadSlot) old_of_new[next[new_of_old[i]]++] = static_cast<std::uint32_t>(i);
    }
  }
  // Then inside each cell its surfels by blocks of 1/8 of the cell in
  // Morton order (a counting sort: inside a block, in slot order).
  const float cs = static_cast<float>(config_.cell_size), scale = 8.0f / cs;
  constexpr std::size_t kBlocks = 512;
#pragma omp parallel
  {
    std::vector<std::uint16_t> block;
    std::vector<std::uint32_t> sorted;
    std::array<std::uint32_t, kBlocks + 1> bcount;
#pragma omp for schedule(dynamic, 1)
    for (long c = 0; c < static_cast<long>(n_cells); ++c) {
      const auto C = static_cast<std::size_t>(c);
      std::uint32_t* members = old_of_new.data() + start[C];
      const std::size_t m = start[C + 1] - start[C];
      const Eigen::Vector3f origin = cellCoords(cells[C].key).cast<float>() * cs;
      block.resize(m);
      sorted.resize(m);
      bcount.fill(0);
      for (std::size_t k = 0; k < m; ++k) {
        block[k] = static_cast<std::uint16_t>(blockMorton(position[members[k]], origin, scale));
        ++bcount[block[k] + 1];
      }
      for (std::size_t b = 0; b < kBlocks; ++b) bcount[b + 1] += bcount[b];
      for (std::size_t k = 0; k < m; ++k) sorted[bcount[block[k]]++] = members[k];
      std::copy(sorted.begin(), sorted.end(), members);
    }
  }
  // Dead slots already hold kDeadSlot; every live one is overwritten here.
  const auto N = static_cast<long>(n);
#pragma omp parallel for schedule(static)
  for (long k = 0; k < N; ++k) new_of_old[old_of_new[static_cast<std::size_t>(k)]] = static_cast<std::uint32_t>(k);
  // Each array is gathered into a scratch array of its type, which then
  // takes the array's old storage for the next one: the pages are reused
  // instead of faulted in anew at every reorder.
  const auto gather = [&](auto& v, auto& scratch) {
    // As much room as the array had (at least its n live slots): a reorder
    // never shrinks it, so the next surfels do not make it grow (copied, in
    // one frame) again.
    if (scratch.capacity() < v.capacity()) scratch.reserve(v.capacity());
    scratch.resize(n);
#pragma omp parallel for schedule(static)
    for (long k = 0; k < N; ++k) scratch[static_cast<std::size_t>(k)] = v[old_of_new[static_cast<std::size_t>(k)]];
    v.swap(scratch);
  };
  gather(position, sc.v3);
  gather(normal, sc.v3);
  gather(colour, sc.v3);
  gather(confidence, sc.f);
  gather(radius, sc.f);
  gather(p_object, sc.f);
  gather(init_time, sc.i32);
  gather(last_update, sc.i32);
  gather(instance, sc.i32);
  gather(observations, sc.u16);
  gather(refine_count, sc.u8);
  gather(refine_frames, sc.u8);
  gather(label_votes, sc.u8);
  gather(alive, sc.u8);
  gather(cell_, sc.key);
  // Each cell's members are now one run of slots.
  slot_in_cell_.assign(n, 0);
  for (std::size_t c = 0; c < cells.size(); ++c) {
    auto& list = *cells[c].list;
    for (std::size_t k = 0; k < list.size(); ++k) {
      list[k] = static_cast<std::uint32_t>(start[c] + k);
      slot_in_cell_[start[c] + k] = static_cast<std::uint32_t>(k);
    }
  }
  free_.clear();
  add_cache_.reset();  // buckets may go below
  // The unstable queue follows its surfels; entries of dead slots go.
  for (auto it = unstable_due_.begin(); it != unstable_due_.end();) {
    std::vector<std::uint32_t> moved_slots;
    moved_slots.reserve(it->second.size());
    for (const std::uint32_t i : it->second) {
      if (new_of_old[i] != kDeadSlot) moved_slots.push_back(new_of_old[i]);
    }
    if (moved_slots.empty()) {
      it = unstable_due_.erase(it);
    } else {
      it->second.swap(moved_slots);
      ++it;
    }
  }
  if (mapping) {
    mapping->resize(n_slots);
    for (std::size_t i = 0; i < n_slots; ++i) {
      (*mapping)[i] = new_of_old[i] == kDeadSlot ? -1 : static_cast<std::int64_t>(new_of_old[i]);
    }
  }
}

std::size_t SurfelMap::reorderRange(std::size_t first, std::size_t count, std::vector<std::int64_t>* mapping) {
  const std::size_t n_slots = slots();
  if (mapping) {
    mapping->resize(n_slots);
    for (std::size_t i = 0; i < n_slots; ++i) (*mapping)[i] = alive[i] ? static_cast<std::int64_t>(i) : -1;
  }
  if (first >= n_slots) return n_slots;
  const std::size_t last = first + std::min(count, n_slots - first), n = last - first;
  // The key of reorder(): the cell's Morton code, then the block's inside
  // the cell, then the old slot.
  struct Key {
    std::uint64_t cell;
    std::uint32_t block, slot;
  };
  std::vector<Key> keys;
  keys.reserve(n);
  ReorderScratch& sc = reorder_scratch_;
  std::vector<std::uint32_t>& old_of_new = sc.old_of_new;
  std::vector<std::uint32_t>& new_of_old = sc.new_of_old;
  old_of_new.clear();
  const float cs = static_cast<float>(config_.cell_size), scale = 8.0f / cs;
  CellKey key = 0;
  std::uint64_t code = 0;
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  bool have_key = false;
  for (std::size_t i = first; i < last; ++i) {
    if (!alive[i]) continue;
    if (!have_key || cell_[i] != key) {
      key = cell_[i];
      const Eigen::Vector3i c = cellCoords(key);
      code = cellMorton(c);
      origin = c.cast<float>() * cs;
      have_key = true;
    }
    keys.push_back({code, blockMorton(position[i], origin, scale), static_cast<std::uint32_t>(i)});
  }
  // Sorted as one 64-bit word each: the cell's rank among the range's
  // cells, the block, the slot's offset in the range.
  std::vector<std::uint64_t> codes;
  for (std::size_t k = 0; k < keys.size(); ++k) {
    if (k == 0 || keys[k].cell != keys[k - 1].cell) codes.push_back(keys[k].cell);
  }
  std::sort(codes.begin(), codes.end());
  codes.erase(std::unique(codes.begin(), codes.end()), codes.end());
  const int slot_bits = util::bitsFor(n), key_bits = util::bitsFor(codes.size()) + 9 + slot_bits;
  std::vector<std::uint64_t> packed(keys.size());
  if (key_bits <= 64) {
    std::uint64_t rank = 0;
    for (std::size_t k = 0; k < keys.size(); ++k) {
      if (k == 0 || keys[k].cell != keys[k - 1].cell) {
        rank = static_cast<std::uint64_t>(std::lower_bound(codes.begin(), codes.end(), keys[k].cell) - codes.begin());
      }
      packed[k] = (rank << 9 | keys[k].block) << slot_bits | (keys[k].slot - first);
    }
    util::radixSort(packed, 0, key_bits, sc.key_sort);
  } else {
    // More cells and slots than a word has bits for (at no real range size): by the whole key.
    std::sort(keys.begin(), keys.end(), [](const Key& x, const Key& y) {
      return x.cell != y.cell ? x.cell < y.cell : x.block != y.block ? x.block < y.block : x.slot < y.slot;
    });
    for (std::size_t k = 0; k < keys.size(); ++k) packed[k] = keys[k].slot - first;
  }
  const std::uint64_t slot_mask = slot_bits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << slot_bits) - 1;
  const std::size_t live = keys.size();
  for (const std::uint64_t k : packed) old_of_new.push_back(static_cast<std::uint32_t>(first + (k & slot_mask)));
  for (std::size_t i = first; i < last; ++i) {
    if (!alive[i]) old_of_new.push_back(static_cast<std::uint32_t>(i));  // the dead slots at the end
  }
  new_of_old.resize(n);
  for (std::size_t k = 0; k < n; ++k) new_of_old[old_of_new[k] - first] = static_cast<std::uint32_t>(first + k);
  const auto permute = [&](auto& v, auto& scratch) {
    scratch.resize(n);
    for (std::size_t k = 0; k < n; ++k) scratch[k] = v[old_of_new[k]];
    std::copy(scratch.begin(), scratch.end(), v.begin() + static_cast<std::ptrdiff_t>(first));
  };
  permute(position, sc.v3);
  permute(normal, sc.v3);
  permute(colour, sc.v3);
  permute(confidence, sc.f);
  permute(radius, sc.f);
  permute(p_object, sc.f);
  permute(init_time, sc.i32);
  permute(last_update, sc.i32);
  permute(instance, sc.i32);
  permute(observations, sc.u16);
  permute(refine_count, sc.u8);
  permute(refine_frames, sc.u8);
  permute(label_votes, sc.u8);
  permute(alive, sc.u8);
  permute(cell_, sc.key);
  permute(slot_in_cell_, sc.u32);  // a surfel keeps its place in its cell's list
  // Each cell's list names the surfels' new slots.
  std::vector<std::uint32_t>* list = nullptr;
  for (std::size_t s = first; s < first + live; ++s) {
    if (!list || cell_[s] != key) {
      key = cell_[s];
      list = &cells_.find(key)->second;
    }
    (*list)[slot_in_cell_[s]] = static_cast<std::uint32_t>(s);
  }
  // The unstable queue follows its surfels; entries of dead slots go.
  add_cache_.reset();
  for (auto it = unstable_due_.begin(); it != unstable_due_.end();) {
    std::vector<std::uint32_t>& due = it->second;
    std::size_t kept = 0;
    for (const std::uint32_t i : due) {
      if (i < first || i >= last) {
        due[kept++] = i;
      } else if (const std::uint32_t j = new_of_old[i - first]; j < first + live) {
        due[kept++] = j;
      }
    }
    due.resize(kept);
    it = due.empty() ? unstable_due_.erase(it) : std::next(it);
  }
  // The range's dead slots are its last ones now; the next adds take them in order.
  free_.erase(std::remove_if(free_.begin(), free_.end(), [&](std::uint32_t i) { return i >= first && i < last; }),
              free_.end());
  for (std::size_t s = last; s-- > first + live;) free_.push_back(static_cast<std::uint32_t>(s));
  if (mapping) {
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t o = old_of_new[k];
      (*mapping)[o] = k < live ? static_cast<std::int64_t>(first + k) : -1;
    }
  }
  return last;
}

std::size_t SurfelMap::reorderScratchBytes() const {
  const ReorderScratch& s = reorder_scratch_;
  return s.v3.capacity() * sizeof(Eigen::Vector3f) + s.f.capacity() * sizeof(float) +
         s.i32.capacity() * sizeof(std::int32_t) + s.u16.capacity() * sizeof(std::uint16_t) + s.u8.capacity() +
         s.key.capacity() * sizeof(CellKey) +
         (s.u32.capacity() + s.old_of_new.capacity() + s.new_of_old.capacity()) * sizeof(std::uint32_t);
}

std::size_t SurfelMap::removeStaleUnstable(int now) {
  std::size_t removed = 0;
  while (!unstable_due_.empty() && unstable_due_.begin()->first <= now) {
    std::vector<std::uint32_t> due = std::move(unstable_due_.begin()->second);
    if (add_cache_.due == &unstable_due_.begin()->second) add_cache_.due = nullptr;
    unstable_due_.erase(unstable_due_.begin());
    std::sort(due.begin(), due.end());
    // The slots lie scattered over the arrays: the ones a few entries ahead
    // are fetched early, so that the misses overlap.
    constexpr std::size_t kAhead = 16;
    for (std::size_t k = 0; k < due.size(); ++k) {
      if (k + kAhead < due.size()) {
        const std::uint32_t a = due[k + kAhead];
        __builtin_prefetch(&alive[a]);
        __builtin_prefetch(&confidence[a]);
        __builtin_prefetch(&last_update[a]);
        __builtin_prefetch(&observations[a]);
        __builtin_prefetch(&cell_[a]);
        __builtin_prefetch(&slot_in_cell_[a]);
      }
      const std::uint32_t i = due[k];
      // A reused slot is judged on its current surfel's own times.
      if (!alive[i] || isStable(i)) continue;
      const int timeout = unstableTimeout(observations[i]);
      if (now - last_update[i] >= timeout) {
        remove(i);
        ++removed;
      } else {
        // Due after now: never a bucket this call still takes.
        unstable_due_[last_update[i] + timeout].push_back(i);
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
