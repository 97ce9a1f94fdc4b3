#include "instamap/map/surfel_fusion.hpp"

#include "fusion_association_kernel.hpp"
#include "instamap/util/simd.hpp"
#include "../util/radix_sort.hpp"
#include "../util/row_chunks.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include <omp.h>

namespace instamap::map {
namespace {

constexpr std::uint64_t kNoOwner = ~std::uint64_t{0};
constexpr std::int64_t kNone = -1;
constexpr int kLeftItsCell = -2;  // target_px_ of an owner whose surfel left its cell

std::uint64_t packOwner(float dist2, std::uint32_t pixel) {
  std::uint32_t bits;
  std::memcpy(&bits, &dist2, sizeof bits);
  return (static_cast<std::uint64_t>(bits) << 32) | pixel;
}

}  // namespace

PixelMatch associatePixel(const AssociationPlanes& p, int u, int v) {
  PixelMatch m;
  const int W = p.width, H = p.height;
  const std::size_t pix = static_cast<std::size_t>(v) * static_cast<std::size_t>(W) + static_cast<std::size_t>(u);
  const float z = p.depth[pix];
  const float* nc = p.normal + 3 * pix;
  if (z <= 0.0f || std::isnan(nc[0])) return m;
  m.valid = true;
  const float win = depthWindow(p.window, p.window_quadratic, z);
  const float* R = p.R;
  const float wx = R[0] * nc[0] + R[1] * nc[1] + R[2] * nc[2], wy = R[3] * nc[0] + R[4] * nc[1] + R[5] * nc[2],
              wz = R[6] * nc[0] + R[7] * nc[1] + R[8] * nc[2];
  float best_conf = 0.0f;
  for (int dy = -1; dy <= 1; ++dy) {
    const int y = v + dy;
    if (y < 0 || y >= H) continue;
    for (int dx = -1; dx <= 1; ++dx) {
      const int x = u + dx;
      if (x < 0 || x >= W) continue;
      const std::size_t t = static_cast<std::size_t>(y) * static_cast<std::size_t>(W) + static_cast<std::size_t>(x);
      const std::int32_t j = p.index[t];
      if (j < 0) continue;
      const float conf = p.model_confidence[t];
      const bool stable = conf > p.stable_confidence;
      const float dz = p.model_depth[t] - z;
      if (dz < -win) {
        // The model lies in front of what the sensor sees through it: free space violated.
        if (dx == 0 && dy == 0 && p.free_space_removal && !stable) m.doomed = j;
        continue;
      }
      const float* mn = p.model_normal + 3 * t;
      if (dz > win || wx * mn[0] + wy * mn[1] + wz * mn[2] < p.min_cos_normal) continue;  // another surface
      const float* c = p.centre + 2 * t;  // projected once, in the index map
      const float du = c[0] - static_cast<float>(u), dv = c[1] - static_cast<float>(v);
      const float d2 = du * du + dv * dv;
      if (d2 < m.best_d2 || (d2 == m.best_d2 && conf > best_conf)) {
        m.best_d2 = d2;
        m.best = j;
        m.best_px = static_cast<std::int32_t>(t);
        best_conf = conf;
      }
      if (stable && d2 < m.best_stable_d2) {
        m.best_stable_d2 = d2;
        m.best_stable = j;
        m.best_stable_px = static_cast<std::int32_t>(t);
      }
    }
  }
  return m;
}

AssociationPlanes associationPlanes(const preprocess::FramePyramid& frame, const RenderedModel& index_map, const Pose& T,
                                    const FusionConfig& config, float stable_confidence) {
  const preprocess::Level& L0 = frame.levels[0];
  const int W = frame.raw_depth.cols, H = frame.raw_depth.rows;
  for (const cv::Mat* m : {&frame.raw_depth, &L0.normal, &index_map.index, &index_map.levels[0].depth,
                           &index_map.confidence, &index_map.levels[0].normal, &index_map.centre_px}) {
    if (!m->isContinuous() || m->rows != H || m->cols != W) {
      throw std::invalid_argument("SurfelFusion::fuse: the frame and the index map must be dense images of one size");
    }
  }
  AssociationPlanes p;
  p.depth = frame.raw_depth.ptr<float>();
  p.normal = L0.normal.ptr<float>();
  p.index = index_map.index.ptr<std::int32_t>();
  p.model_depth = index_map.levels[0].depth.ptr<float>();
  p.model_confidence = index_map.confidence.ptr<float>();
  p.model_normal = index_map.levels[0].normal.ptr<float>();
  p.centre = index_map.centre_px.ptr<float>();
  p.width = W;
  p.height = H;
  const Eigen::Matrix3f R = T.linear().cast<float>();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) p.R[3 * r + c] = R(r, c);
  p.stable_confidence = stable_confidence;
  p.min_cos_normal = static_cast<float>(std::cos(config.normal_angle_deg * M_PI / 180.0));
  p.window = static_cast<float>(config.depth_window);
  p.window_quadratic = static_cast<float>(config.depth_window_quadratic);
  p.free_space_removal = config.free_space_removal;
  return p;
}

namespace {

/// Pass 1 row by row, in parallel: each row's matches (the lanes where they
/// fit, the reference elsewhere) go to use(v, row) on the thread that made them.
template <typename Use>
void matchRows(const AssociationPlanes& planes, bool simd, const Use& use) {
  const int W = planes.width, H = planes.height;
  const bool vectorised = simd && simd::enabled();
#pragma omp parallel
  {
    detail::MatchRow row;
    row.resize(W);
#pragma omp for schedule(static, util::kRowChunk)
    for (int v = 0; v < H; ++v) {
      const int n = vectorised && v >= 1 && v < H - 1 ? detail::associateRowSimd(planes, v, row) : 0;
      for (int u = 0; u < W; ++u) {
        if (u == 1 && n > 0) u += n;  // [1, 1 + n) came from the lanes
        if (u < W) row.set(u, associatePixel(planes, u, v));
      }
      use(v, row);
    }
  }
}

}  // namespace

std::vector<PixelMatch> associateImage(const AssociationPlanes& planes, bool simd) {
  const auto W = static_cast<std::size_t>(planes.width);
  std::vector<PixelMatch> out(W * static_cast<std::size_t>(planes.height));
  matchRows(planes, simd, [&](int v, const detail::MatchRow& row) {
    for (std::size_t u = 0; u < W; ++u) out[static_cast<std::size_t>(v) * W + u] = row.at(static_cast<int>(u));
  });
  return out;
}

void fuseMeasurement(SurfelMap& m, std::size_t i, const Eigen::Vector3f& p, const Eigen::Vector3f& n,
                     const Eigen::Vector3f& colour, float radius, float alpha, int now, float max_radius_growth) {
  const float c = m.confidence[i], total = c + alpha;
  if (radius <= max_radius_growth * m.radius[i]) {
    m.position[i] = (c * m.position[i] + alpha * p) / total;
    Eigen::Vector3f nn = c * m.normal[i] + alpha * n;
    const float len = nn.norm();
    if (len > 1e-6f) m.normal[i] = nn / len;
    m.radius[i] = (c * m.radius[i] + alpha * radius) / total;
  }
  m.colour[i] = (c * m.colour[i] + alpha * colour) / total;
  m.confidence[i] = total;
  m.last_update[i] = now;
}

void foldSurfel(SurfelMap& m, std::size_t i, std::size_t j) {
  const float ci = m.confidence[i], cj = m.confidence[j], c = ci + cj;
  const float wi = c > 0.0f ? ci / c : 0.5f, wj = 1.0f - wi;
  const Eigen::Vector3f n = wi * m.normal[i] + wj * m.normal[j];
  if (n.norm() > 1e-6f) m.normal[i] = n.normalized();
  m.position[i] = wi * m.position[i] + wj * m.position[j];
  m.radius[i] = std::max(m.radius[i], m.radius[j]);
  m.colour[i] = wi * m.colour[i] + wj * m.colour[j];
  m.confidence[i] = c;
  const float oi = m.observations[i], oj = m.observations[j];
  if (oi + oj > 0.0f) m.p_object[i] = (oi * m.p_object[i] + oj * m.p_object[j]) / (oi + oj);
  m.observations[i] = static_cast<std::uint16_t>(std::min(65535.0f, oi + oj));
  m.init_time[i] = std::min(m.init_time[i], m.init_time[j]);
  m.last_update[i] = std::max(m.last_update[i], m.last_update[j]);
}

FusionStats SurfelFusion::fuse(SurfelMap& map, const preprocess::FramePyramid& frame, const RenderedModel& index_map,
                               const Pose& T, int now, const PixelSemantics* semantics) const {
  FusionStats stats;
  const preprocess::Level& L0 = frame.levels[0];
  const Intrinsics& K = L0.K;
  const int W = frame.raw_depth.cols, H = frame.raw_depth.rows, N = W * H;
  candidate_.resize(static_cast<std::size_t>(N));
  target_px_.resize(static_cast<std::size_t>(N));
  doomed_.resize(static_cast<std::size_t>(N));
  merged_.resize(static_cast<std::size_t>(N));
  // A surfel of the index map sits at exactly one pixel, so its owner is
  // kept at that pixel: pixel-local, not at a scattered surfel slot.
  if (owner_size_ != static_cast<std::size_t>(N)) {
    owner_ = std::make_unique<std::atomic<std::uint64_t>[]>(static_cast<std::size_t>(N));
    owner_size_ = static_cast<std::size_t>(N);
  }
  std::atomic<std::uint64_t>* owner = owner_.get();
  // The per-pixel planes start empty (filled in parallel: 7 MB at 640x480).
#pragma omp parallel for schedule(static)
  for (int k = 0; k < N; ++k) {
    const auto px = static_cast<std::size_t>(k);
    owner[k].store(kNoOwner, std::memory_order_relaxed);
    candidate_[px] = kNone;
    target_px_[px] = -1;
    doomed_[px] = kNone;
    merged_[px] = -1;
  }
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  const float fx = static_cast<float>(K.fx), fy = static_cast<float>(K.fy), cx = static_cast<float>(K.cx),
              cy = static_cast<float>(K.cy);
  const float merge_factor = static_cast<float>(config_.merge_distance);

  // Pass 1: each valid pixel looks for the surfel nearest its ray in a 3x3
  // window of the point index map, agreeing in depth and normal; a surfel
  // keeps the pixel nearest its projected centre.
  // The window's surfels are read from the index map's planes (index,
  // depth, normal, confidence, centre), not from the scattered surfel arrays.
  const AssociationPlanes planes = associationPlanes(frame, index_map, T, config_, map.stableConfidence());
  matchRows(planes, config_.simd, [&](int v, const detail::MatchRow& row) {
    for (int u = 0; u < W; ++u) {
      const auto U = static_cast<std::size_t>(u);
      if (!row.valid[U]) continue;
      const std::size_t pix = static_cast<std::size_t>(v * W + u);
      if (row.doomed[U] >= 0) doomed_[pix] = row.doomed[U];
      const std::int64_t best = row.best[U], best_stable = row.best_stable[U];
      if (best < 0) continue;  // no surfel for this pixel: a new one (pass 3)
      std::int64_t target = best;
      int target_px = row.best_px[U];
      const auto B = static_cast<std::size_t>(best);
      if (config_.merge_redundant && best_stable >= 0 && best_stable != best && !map.isStable(B)) {
        // An unstable surfel coinciding with a stable one is redundant.
        const auto S = static_cast<std::size_t>(best_stable);
        if ((map.position[S] - map.position[B]).norm() < merge_factor * map.radius[S]) {
          merged_[pix] = row.best_px[U];
          target = best_stable;
          target_px = row.best_stable_px[U];
        }
      }
      candidate_[pix] = target;
      target_px_[pix] = target_px;
      const float d2 = target == best ? row.best_d2[U] : row.best_stable_d2[U];
      const std::uint64_t key = packOwner(d2, static_cast<std::uint32_t>(pix));
      std::atomic<std::uint64_t>& slot = owner[static_cast<std::size_t>(target_px)];
      std::uint64_t cur = slot.load(std::memory_order_relaxed);
      while (key < cur && !slot.compare_exchange_weak(cur, key, std::memory_order_relaxed)) {
      }
    }
  });

  // Pass 2: owners update their surfel (each surfel once: no races); other
  // proposing pixels are covered by it and add nothing.
  const float sigma = static_cast<float>(config_.confidence_sigma), min_cos = static_cast<float>(config_.min_incidence_cos),
              max_r = static_cast<float>(config_.max_radius), growth = static_cast<float>(config_.max_radius_growth);
  // measurementConfidence per pixel, computed once for this image size,
  // principal point and sigma.
  const std::array<float, 5> alpha_key{static_cast<float>(W), static_cast<float>(H), cx, cy, sigma};
  if (alpha_key_ != alpha_key) {
    alpha_.resize(static_cast<std::size_t>(N));
#pragma omp parallel for schedule(static)
    for (int v = 0; v < H; ++v) {
      for (int u = 0; u < W; ++u) {
        alpha_[static_cast<std::size_t>(v * W + u)] =
            measurementConfidence(static_cast<float>(u), static_cast<float>(v), cx, cy, sigma);
      }
    }
    alpha_key_ = alpha_key;
  }
  const float* alpha = alpha_.data();
  // The measurement of pixel (u, v) as a surfel, in world coordinates; the
  // same for updating a surfel (pass 2) and for adding one (pass 3).
  auto measure = [&](int u, int v) {
    const float z = frame.raw_depth.at<float>(v, u);
    const Eigen::Vector3f pc((static_cast<float>(u) - cx) * z / fx, (static_cast<float>(v) - cy) * z / fy, z);
    const cv::Vec3f& nc = L0.normal.at<cv::Vec3f>(v, u);
    const Eigen::Vector3f ncv(nc[0], nc[1], nc[2]);
    const cv::Vec3b& bgr = frame.colour.at<cv::Vec3b>(v, u);
    Surfel m;
    m.position = R * pc + t;
    m.normal = R * ncv;
    m.colour = Eigen::Vector3f(bgr[2], bgr[1], bgr[0]);
    m.radius = surfelRadius(z, fx, ncv.dot(-pc.normalized()), min_cos, max_r);
    m.confidence = alpha[static_cast<std::size_t>(v * W + u)];
    return m;
  };
  // The owners' surfels are updated in slot order: the surfels of a view lie
  // in runs of slots (the map's spatial order), so that each run's cache
  // lines are fetched once and in address order, not again for every image
  // row that sees it. Each surfel has one owner, so the order changes no
  // value. The owners are read from the index map's pixels, where each is kept.
  const std::int32_t* index_px = index_map.index.ptr<std::int32_t>();
  row_owners_.resize(static_cast<std::size_t>(H) + 1);
#pragma omp parallel for schedule(static, util::kRowChunk)
  for (int v = 0; v < H; ++v) {
    std::size_t n = 0;
    for (std::size_t q = static_cast<std::size_t>(v * W), e = q + static_cast<std::size_t>(W); q < e; ++q) {
      n += owner[q].load(std::memory_order_relaxed) != kNoOwner;
    }
    row_owners_[static_cast<std::size_t>(v) + 1] = n;
  }
  row_owners_[0] = 0;
  for (int v = 0; v < H; ++v) row_owners_[static_cast<std::size_t>(v) + 1] += row_owners_[static_cast<std::size_t>(v)];
  owners_.resize(row_owners_.back());
#pragma omp parallel for schedule(static, util::kRowChunk)
  for (int v = 0; v < H; ++v) {
    std::size_t k = row_owners_[static_cast<std::size_t>(v)];
    for (std::size_t q = static_cast<std::size_t>(v * W), e = q + static_cast<std::size_t>(W); q < e; ++q) {
      const std::uint64_t o = owner[q].load(std::memory_order_relaxed);
      // The surfel at q is the one its owner proposed: slot, then the owner's pixel.
      if (o != kNoOwner) owners_[k++] = static_cast<std::uint64_t>(index_px[q]) << 32 | (o & 0xFFFFFFFFu);
    }
  }
  util::radixSort(owners_, 32, util::bitsFor(map.slots()), owners_tmp_);
  const std::uint64_t* owners = owners_.data();
  const auto n_owners = static_cast<std::ptrdiff_t>(owners_.size());
  // Ahead of the hardware's own fetching, which follows each array alone.
  constexpr std::ptrdiff_t kAhead = 8;
  auto prefetch = [&](std::size_t k) {
    __builtin_prefetch(&map.position[k], 1);
    __builtin_prefetch(&map.normal[k], 1);
    __builtin_prefetch(&map.colour[k], 1);
    __builtin_prefetch(&map.confidence[k], 1);
    __builtin_prefetch(&map.radius[k], 1);
    __builtin_prefetch(&map.last_update[k], 1);
    __builtin_prefetch(&map.observations[k], 1);
    map.prefetchCell(k);
  };
  // The owners' pixels are scattered over the image (the owners go in slot
  // order): their measurement's planes are fetched ahead too.
  const float* depth_px = frame.raw_depth.ptr<float>();
  const float* normal_px = L0.normal.ptr<float>();
  const std::uint8_t* colour_px = frame.colour.ptr<std::uint8_t>();
  auto prefetchPixel = [&](std::size_t q) {
    __builtin_prefetch(depth_px + q);
    __builtin_prefetch(normal_px + 3 * q);
    __builtin_prefetch(colour_px + 3 * q);
    __builtin_prefetch(alpha + q);
  };
  std::size_t updated = 0;
#pragma omp parallel for schedule(static) reduction(+ : updated)
  for (std::ptrdiff_t k = 0; k < n_owners; ++k) {
    if (k + kAhead < n_owners) {
      prefetch(static_cast<std::size_t>(owners[k + kAhead] >> 32));
      prefetchPixel(static_cast<std::size_t>(owners[k + kAhead] & 0xFFFFFFFFu));
    }
    const auto i = static_cast<std::size_t>(owners[k] >> 32);
    const auto pix = static_cast<std::size_t>(owners[k] & 0xFFFFFFFFu);
    const int u = static_cast<int>(pix % static_cast<std::size_t>(W)), v = static_cast<int>(pix / static_cast<std::size_t>(W));
    const Surfel m = measure(u, v);
    fuseMeasurement(map, i, m.position, m.normal, m.colour, m.radius, m.confidence, now, growth);
    if (semantics) {
      // p_o: running average over the frames that observed the surfel.
      if (updatesObjectProbability(*semantics, map.instance[i])) {
        const float po = semantics->p_object.at<float>(v, u);
        const auto obs = static_cast<float>(map.observations[i]);
        map.p_object[i] = (map.p_object[i] * obs + po) / (obs + 1.0f);
      }
      const int inst = semantics->instance.at<int>(v, u);
      if (inst != 0) {
        if (config_.label_vote) {
          voteLabel(map.instance[i], map.label_votes[i], inst);
        } else {
          map.instance[i] = inst;
        }
      }
    }
    if (map.observations[i] < 65535) ++map.observations[i];
    ++updated;
    // Whether the update took it out of its cell, while its position is
    // at hand (re-filed below, serially, in pixel order).
    if (map.leftItsCell(i)) target_px_[pix] = kLeftItsCell;
  }
  stats.updated = updated;

  // Pass 3: unmatched valid pixels become new unstable surfels, measured
  // row by row in parallel, then added in pixel order.
  new_surfels_.resize(static_cast<std::size_t>(H));
#pragma omp parallel for schedule(static, util::kRowChunk)
  for (int v = 0; v < H; ++v) {
    std::vector<Surfel>& row = new_surfels_[static_cast<std::size_t>(v)];
    row.clear();
    for (int u = 0; u < W; ++u) {
      const std::size_t pix = static_cast<std::size_t>(v * W + u);
      if (candidate_[pix] != kNone) continue;
      if (frame.raw_depth.at<float>(v, u) <= 0.0f || std::isnan(L0.normal.at<cv::Vec3f>(v, u)[0])) continue;
      Surfel s = measure(u, v);
      s.init_time = s.last_update = now;
      s.observations = 1;
      if (semantics) {
        s.p_object = semantics->p_object.at<float>(v, u);
        s.instance = semantics->instance.at<int>(v, u);
        s.label_votes = s.instance != 0 ? 1 : 0;
      }
      row.push_back(s);
    }
  }
  std::size_t measured = 0;
  for (const std::vector<Surfel>& row : new_surfels_) measured += row.size();
  stats.added = map.addRows(new_surfels_);
  stats.dropped_capacity = measured - stats.added;

  // Pass 4: clean-up of surfels no pixel updated, then the owners' bookkeeping.
  // The index map's surfel at pixel q was updated when q has an owner. The
  // pixels are read row by row in parallel into events (slot << 2 | kind);
  // the map changes serially, in pixel order: removals, then re-filing.
  auto updatedThisFrame = [&](std::size_t q) { return owner[q].load(std::memory_order_relaxed) != kNoOwner; };
  enum : std::uint64_t { kFreeSpace = 0, kMerged = 1, kMoved = 2 };
  const int* index_at = index_map.index.ptr<int>();
  events_.resize(static_cast<std::size_t>(H));
#pragma omp parallel for schedule(static, util::kRowChunk)
  for (int v = 0; v < H; ++v) {
    std::vector<std::uint64_t>& row = events_[static_cast<std::size_t>(v)];
    row.clear();
    for (std::size_t pix = static_cast<std::size_t>(v * W), e = pix + static_cast<std::size_t>(W); pix < e; ++pix) {
      const std::int64_t d = doomed_[pix];  // the surfel at this very pixel
      if (d >= 0 && !updatedThisFrame(pix)) row.push_back(static_cast<std::uint64_t>(d) << 2 | kFreeSpace);
      // Its pixel's measurement went to the stable surfel it coincides with.
      const int mq = merged_[pix];
      if (mq >= 0 && !updatedThisFrame(static_cast<std::size_t>(mq))) {
        row.push_back(static_cast<std::uint64_t>(index_at[mq]) << 2 | kMerged);
      }
      // An owner whose surfel left its cell (marked in pass 2).
      if (target_px_[pix] == kLeftItsCell) row.push_back(static_cast<std::uint64_t>(candidate_[pix]) << 2 | kMoved);
    }
  }
  for (const std::vector<std::uint64_t>& row : events_) {
    for (const std::uint64_t e : row) {
      const auto i = static_cast<std::size_t>(e >> 2);
      if ((e & 3) == kMoved || !map.alive[i]) continue;
      map.remove(i);
      ++((e & 3) == kFreeSpace ? stats.removed_free_space : stats.merged);
    }
  }
  for (const std::vector<std::uint64_t>& row : events_) {
    for (const std::uint64_t e : row)
      if ((e & 3) == kMoved) map.moved(static_cast<std::size_t>(e >> 2));
  }

  // Pass 5: the stable surfels the index map's nearest ones hide, where they
  // are a second layer of the same surface, are folded into the surfel in
  // front. Found in parallel, applied serially in (front, hidden) order.
  if (config_.merge_layers && !index_map.hidden.empty()) {
    const float layer_cos = planes.min_cos_normal;
    const auto n_hidden = static_cast<long>(index_map.hidden.size());
    const std::uint64_t* hidden = index_map.hidden.data();
    const auto threads = static_cast<std::size_t>(omp_get_max_threads());
    if (layers_.size() < threads) layers_.resize(threads);
    for (std::vector<std::uint64_t>& l : layers_) l.clear();  // a thread that runs no iteration adds nothing
#pragma omp parallel
    {
      std::vector<std::uint64_t>& mine = layers_[static_cast<std::size_t>(omp_get_thread_num())];
#pragma omp for schedule(static) nowait
      for (long k = 0; k < n_hidden; ++k) {
        const auto j = static_cast<std::size_t>(hidden[k] & 0xFFFFFFFFu);
        if (!map.alive[j] || !map.isStable(j)) continue;
        const std::int32_t front = index_px[hidden[k] >> 32];
        if (front < 0) continue;
        const auto i = static_cast<std::size_t>(front);
        if (!map.alive[i] || !map.isStable(i) || map.instance[i] != map.instance[j]) continue;
        if (!redundantLayer(map.position[i], map.normal[i], map.radius[i], map.position[j], map.normal[j], layer_cos)) continue;
        mine.push_back(static_cast<std::uint64_t>(i) << 32 | j);
      }
    }
    layer_list_.clear();
    for (const std::vector<std::uint64_t>& l : layers_) layer_list_.insert(layer_list_.end(), l.begin(), l.end());
    std::sort(layer_list_.begin(), layer_list_.end());
    for (std::size_t k = 0; k < layer_list_.size(); ++k) {
      const auto i = static_cast<std::size_t>(layer_list_[k] >> 32), j = static_cast<std::size_t>(layer_list_[k] & 0xFFFFFFFFu);
      foldSurfel(map, i, j);
      map.remove(j);
      ++stats.merged_layers;
      if (k + 1 == layer_list_.size() || (layer_list_[k + 1] >> 32) != i) map.moved(i);  // after its last fold
    }
  }
  stats.removed_stale = map.removeStaleUnstable(now);
  return stats;
}

}  // namespace instamap::map
