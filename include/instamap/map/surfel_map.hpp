#pragma once
/// The surfel map: structure-of-arrays storage with stable indices (until
/// reorder(), which lays the surfels out in spatial order), a free list, a
/// spatial cell index for frustum culling, and the per-surfel fields of
/// ElasticFusion plus the instance label and non-background probability.
#include <cstdint>
#include <functional>
#include <map>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

namespace instamap::map {

struct MapConfig {
  std::size_t capacity = 4'000'000;  ///< maximum number of surfels (memory bound)
  double cell_size = 0.4;            ///< spatial index cell edge (m)
  double stable_confidence = 10.0;   ///< c_stable: surfels above it are stable
  int unstable_timeout = 20;         ///< frames an unstable surfel may go without update
  int single_observation_timeout = 5;  ///< ... and one observed only once (at most unstable_timeout)
  int active_window = 200;           ///< delta_t: older surfels are inactive (object surfels never)
  double object_probability = 0.5;   ///< a labelled surfel belongs to its instance when p_o >= this (or refined)
  /// Frames in which the pipeline lays the whole map out in spatial order
  /// once (0: never), [0, 1e6]. The surfels' spatial order makes the
  /// scattered reads of rendering and fusion cheaper in every frame.
  int reorder_interval = 100;
  /// How the pipeline lays the surfels out: all of them at once every
  /// reorder_interval frames by reorder() (false, the default: one frame of
  /// 40-150 ms at 1.5 M surfels, and spare arrays as large as the map); or a
  /// share of the slots per frame (slots() / reorder_interval of them, in
  /// turn, by reorderRange(): about 1.5 ms a frame at 1.5 M surfels, no
  /// spare arrays). The shares keep the surfels of one region in as many
  /// runs as the ranges that hold them, not in one: on 7-Scenes at 1 thread
  /// the frames were about 30 % slower (docs/benchmarks.md).
  bool reorder_incremental = false;
  /// Reserve the surfel arrays for `capacity` surfels at construction, so that
  /// the map never copies them to grow in the middle of a run (at 1-1.5 M
  /// surfels a growth step of all the arrays took 20-70 ms in one frame). It
  /// reserves address space (about 110 bytes per surfel with the reorder's
  /// scratch); memory is used only as surfels are added. Where that much
  /// address space cannot be reserved, the arrays grow as needed instead.
  bool preallocate = true;
};

/// refine_frames value of a surfel that boundary refinement assigned to its instance.
constexpr std::uint8_t kRefinedSurfel = 0xFF;

using CellKey = std::int64_t;

/// Cell of a world point (cells of `cell_size` metres).
CellKey cellOf(const Eigen::Vector3f& p, float cell_size);
/// Morton (Z-order) code of three 21-bit coordinates: bit k of x, y and z
/// go to bits 3k, 3k + 1 and 3k + 2.
std::uint64_t mortonCode(std::uint32_t x, std::uint32_t y, std::uint32_t z);
/// Integer cell coordinates of a key.
Eigen::Vector3i cellCoords(CellKey key);
CellKey cellKey(const Eigen::Vector3i& c);

/// One surfel's values, for adding and reading back.
struct Surfel {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
  Eigen::Vector3f colour = Eigen::Vector3f::Zero();  ///< RGB in [0, 255]
  float confidence = 0.0f;
  float radius = 0.0f;
  std::int32_t init_time = 0;
  std::int32_t last_update = 0;
  std::int32_t instance = 0;     ///< 0 = none
  float p_object = 0.0f;         ///< non-background probability p_o (frame average)
  std::uint16_t observations = 0;  ///< frames that observed it (for the p_o average)
  std::uint8_t refine_count = 0;   ///< boundary-refinement confidence theta(s)
  std::uint8_t refine_frames = 0;  ///< frames since the refinement window started
  std::uint8_t label_votes = 0;    ///< support of `instance` over competing labels (majority vote)
};

class SurfelMap {
public:
  explicit SurfelMap(const MapConfig& config = {});

  // Structure of arrays (index = surfel id; dead slots have alive == 0).
  std::vector<Eigen::Vector3f> position, normal, colour;
  std::vector<float> confidence, radius, p_object;
  std::vector<std::int32_t> init_time, last_update, instance;
  std::vector<std::uint16_t> observations;
  std::vector<std::uint8_t> refine_count, refine_frames, label_votes, alive;

  /// Adds a surfel; returns its index, or -1 when the map is at capacity.
  std::int64_t add(const Surfel& s);
  /// Adds surfels in order, taking the slots add() one by one would take,
  /// with the slots a few adds ahead fetched early (free slots lie
  /// scattered over the map's arrays). Returns how many were added; the
  /// rest were dropped at capacity.
  std::size_t add(const std::vector<Surfel>& batch);
  /// Adds the rows' surfels in order, taking the slots, cells and unstable
  /// buckets that add() one by one would (the rest dropped at capacity), with
  /// the values written by the OpenMP threads together. Returns how many
  /// were added.
  std::size_t addRows(const std::vector<std::vector<Surfel>>& rows);
  /// Removes surfel i (its slot is reused later).
  void remove(std::size_t i);
  /// Call after changing position[i]: keeps the spatial index right.
  void moved(std::size_t i);
  /// Whether position[i] has left the cell it is filed in (then moved(i)
  /// must be called). Reads only: safe from several threads at once.
  bool leftItsCell(std::size_t i) const;
  /// Fetches the cell leftItsCell(i) compares with ahead of time (a hint).
  void prefetchCell(std::size_t i) const { __builtin_prefetch(&cell_[i]); }
  Surfel get(std::size_t i) const;

  std::size_t size() const { return alive_count_; }  ///< live surfels
  std::size_t slots() const { return position.size(); }  ///< including dead slots
  std::size_t capacity() const { return config_.capacity; }
  std::size_t droppedForCapacity() const { return dropped_; }
  const MapConfig& config() const { return config_; }

  bool isStable(std::size_t i) const { return confidence[i] > stable_; }
  /// c_stable as the confidences' type: isStable(i) is confidence[i] > this.
  float stableConfidence() const { return stable_; }
  /// Active at time `now`: updated within the window, or part of an object.
  bool isActive(std::size_t i, int now) const {
    // The window first: most active surfels pass it, without reading their labels.
    return now - last_update[i] <= config_.active_window || objectInstance(i) != 0;
  }
  /// The instance surfel i belongs to, 0 for background: its label counts
  /// when its averaged p_o reaches object_probability or refinement assigned it.
  std::int32_t objectInstance(std::size_t i) const {
    return instance[i] != 0 && (p_object[i] >= object_p_ || refine_frames[i] == kRefinedSurfel) ? instance[i] : 0;
  }

  /// Every surfel labelled `from` is labelled `into` (two instances found to
  /// be one object); returns how many.
  std::size_t relabelInstance(std::int32_t from, std::int32_t into);

  /// Surfel indices whose cells overlap the axis-aligned box [lo, hi].
  void collectInBox(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, std::vector<std::uint32_t>& out) const;
  /// Sets bit i of `bits` (a bit per slot: (slots() + 63) / 64 words) for
  /// each surfel i whose cell may intersect the convex region where every
  /// plane (n, d) has n . x + d >= 0 (cells tested by their bounding sphere),
  /// looking only at the cells in buckets [first_bucket, last_bucket) of
  /// cells(), so that threads can share the cells (see cellBuckets()).
  void markInPlanes(const std::vector<Eigen::Vector4f>& planes, std::uint64_t* bits, std::size_t first_bucket,
                    std::size_t last_bucket) const;
  /// The number of buckets of cells(), for markInPlanes().
  std::size_t cellBuckets() const { return cells_.bucket_count(); }
  /// Cells and their members (read-only).
  const std::unordered_map<CellKey, std::vector<std::uint32_t>>& cells() const { return cells_; }

  /// Lays the live surfels out again in spatial order, with no dead slots:
  /// cells in Morton (Z-order) of their coordinates, and inside a cell its
  /// surfels by blocks of 1/8 of the cell in Morton order (inside a block,
  /// in their old slot order).
  /// Surfels near each other in space, and so on neighbouring pixels of a
  /// view, then share cache lines and pages. Slot indices change:
  /// `mapping`, when given, receives each old slot's new one (-1 for a dead
  /// slot), so that whoever holds slots can follow. Values and the spatial
  /// index are unchanged. The arrays it needs are kept for the next call
  /// (reorderScratchBytes()): fresh ones would be faulted in page by page.
  void reorder(std::vector<std::int64_t>* mapping = nullptr);

  /// reorder() for the slots [first, first + count) only (clipped to
  /// slots()): the live surfels among them sorted by the same key, then
  /// laid out from `first` on; the range's dead slots after them, the first
  /// that the next add()s take (so that the new surfels of a frame fill them
  /// together). Other slots keep their surfels, and slots() stays. Sorting
  /// the slots range by range in turn lays the map out a share at a time:
  /// each range then holds one sorted run of the surfels of every region it
  /// has. `mapping`, when given, receives each old slot's new one for the
  /// whole map (-1 for a dead slot). Returns the end of the range.
  std::size_t reorderRange(std::size_t first, std::size_t count, std::vector<std::int64_t>* mapping = nullptr);

  /// Removes unstable surfels that went `unstable_timeout` frames without an
  /// update (`single_observation_timeout` while observed once). Amortised
  /// cost is the number of surfels added, not the map size.
  std::size_t removeStaleUnstable(int now);

  /// Bytes of reorder()'s spare arrays (kept between calls; 0 before the first).
  std::size_t reorderScratchBytes() const;

  /// Bytes per surfel slot across all arrays.
  static constexpr std::size_t bytesPerSurfel() {
    return 3 * sizeof(Eigen::Vector3f) + 3 * sizeof(float) + 3 * sizeof(std::int32_t) + sizeof(std::uint16_t) +
           4 * sizeof(std::uint8_t) + sizeof(CellKey) + sizeof(std::uint32_t);
  }

private:
  void unlinkFromCell(std::size_t i);
  /// Frames an unstable surfel observed `observations_so_far` times may go
  /// without an update: fewer while fusion has observed it once only (a
  /// measurement no later frame repeats is noise or left the view). A count of
  /// 0 (not kept by whoever added it) gets the full timeout.
  int unstableTimeout(std::uint16_t observations_so_far) const {
    return observations_so_far == 1 ? std::min(config_.single_observation_timeout, config_.unstable_timeout)
                                    : config_.unstable_timeout;
  }
  /// Writes s's values into slot i and marks it alive (add(), addRows()).
  void writeValues(std::uint32_t i, const Surfel& s);
  /// Files the new surfel i (values written) in cell `key` and in the
  /// unstable bucket of frame `due` (its last update plus unstableTimeout()), as add() does.
  void fileNew(std::uint32_t i, CellKey key, std::int32_t due);
  /// Reserves room for n slots in every per-surfel array (none where that
  /// much cannot be reserved).
  void reserveSlots(std::size_t n);
  MapConfig config_;
  float stable_;  // config_.stable_confidence, as the arrays' type
  float object_p_;  // config_.object_probability, as the arrays' type
  std::vector<CellKey> cell_;         // cell of each slot
  std::vector<std::uint32_t> slot_in_cell_;  // position inside its cell's list
  std::unordered_map<CellKey, std::vector<std::uint32_t>> cells_;
  std::vector<std::uint32_t> free_;
  /// Unstable slots by the frame to check them at (a bucket per frame, a
  /// handful of frames ahead): a check takes its buckets whole, in frame
  /// order and each in slot order, instead of a heap pop per slot.
  std::map<std::int32_t, std::vector<std::uint32_t>> unstable_due_;
  std::size_t alive_count_ = 0, dropped_ = 0;
  // addRows()' scratch, kept between calls (a copy starts with its own).
  std::vector<std::uint32_t> add_slots_;
  std::vector<std::size_t> add_row_start_;
  std::vector<CellKey> add_keys_;
  /// add()'s last cell list and unstable bucket: fusion adds a frame's new
  /// surfels in pixel order, mostly to the cell and the bucket of the one
  /// before. Reset where a cell or a bucket is erased, and in a copy (its
  /// pointers are into this map's containers).
  struct AddCache {
    AddCache() = default;
    AddCache(const AddCache&) {}
    AddCache& operator=(const AddCache&) {
      reset();
      return *this;
    }
    AddCache(AddCache&&) noexcept {}
    AddCache& operator=(AddCache&&) noexcept {
      reset();
      return *this;
    }
    void reset() {
      list = nullptr;
      due = nullptr;
    }
    CellKey key = 0;
    std::vector<std::uint32_t>* list = nullptr;
    std::int32_t due_time = 0;
    std::vector<std::uint32_t>* due = nullptr;
  } add_cache_;
  /// reorder()'s spare arrays, one per element type, kept between calls.
  /// A copy of the map starts without them (they hold nothing of the map).
  struct ReorderScratch {
    ReorderScratch() = default;
    ReorderScratch(const ReorderScratch&) {}
    ReorderScratch& operator=(const ReorderScratch&) { return *this; }
    ReorderScratch(ReorderScratch&&) = default;
    ReorderScratch& operator=(ReorderScratch&&) = default;
    std::vector<Eigen::Vector3f> v3;
    std::vector<float> f;
    std::vector<std::int32_t> i32;
    std::vector<std::uint16_t> u16;
    std::vector<std::uint8_t> u8;
    std::vector<CellKey> key;
    std::vector<std::uint32_t> u32, old_of_new, new_of_old;
    std::vector<std::uint64_t> key_sort;
  } reorder_scratch_;
  static constexpr std::uint32_t kDeadSlot = ~std::uint32_t{0};
};

}  // namespace instamap::map
