#include "instamap/map/splat_renderer.hpp"

#include "instamap/util/simd.hpp"
#include "../util/row_chunks.hpp"
#include "point_projection_kernel.hpp"
#include "splat_kernel.hpp"

#include <cmath>
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <limits>

#include <omp.h>
#include <opencv2/imgproc.hpp>

namespace instamap::map {
namespace {

constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
const float kNaN = std::numeric_limits<float>::quiet_NaN();

/// Depth and index packed so that the smaller depth wins (positive floats
/// order like their bit patterns); ties go to the smaller index.
std::uint64_t pack(float depth, std::uint32_t index) {
  std::uint32_t bits;
  std::memcpy(&bits, &depth, sizeof bits);
  return (static_cast<std::uint64_t>(bits) << 32) | index;
}

/// The surfel the z-buffer holds kAhead pixels after (y, x) in its row, or
/// -1. The resolve loops read one scattered surfel per pixel; fetching the
/// one a few pixels ahead lets those cache misses overlap.
constexpr int kAhead = 8;
std::int64_t surfelAhead(const std::uint64_t* zbuffer, int y, int x, int W) {
  if (x + kAhead >= W) return -1;
  const std::uint64_t key = zbuffer[static_cast<std::size_t>(y * W + x + kAhead)];
  return key == kEmpty ? -1 : static_cast<std::int64_t>(key & 0xFFFFFFFFu);
}

inline void keepNearest(std::uint64_t& slot, std::uint64_t key) {
  if (key < slot) slot = key;
}

constexpr int kMaxDrawThreads = 8;

/// Draws with one depth buffer per thread and set, then merges them. In a
/// parallel region, every thread clears its buffers, calls draw(buffers of
/// this thread: its set s at [s]) around an orphaned `omp for`, and after a
/// barrier each set's buffers are merged into the set's first by a per-pixel
/// minimum. Returns the merged buffer of each set.
template <std::size_t Sets, typename Draw>
std::array<std::uint64_t*, Sets> drawPerThread(const SplatRenderer& r, const std::function<std::uint64_t*(std::size_t)>& buffer,
                                               const Draw& draw) {
  constexpr std::size_t sets = Sets;
  const std::size_t pixels = static_cast<std::size_t>(r.width()) * static_cast<std::size_t>(r.height());
  std::vector<std::uint64_t*> all;
  std::size_t T = 1;
  // Each drawing thread has a buffer of its own (2.4 MB per set at 640x480):
  // at most kMaxDrawThreads of them, so that a many-core machine does not pay
  // memory and merge passes for speed the scattered writes cannot give.
  const int team = std::min(omp_get_max_threads(), kMaxDrawThreads);
#pragma omp parallel num_threads(team)
  {
#pragma omp single
    {
      // Allocated before anyone draws (allocation is not thread-safe).
      T = static_cast<std::size_t>(omp_get_num_threads());
      for (std::size_t b = 0; b < sets * T; ++b) all.push_back(buffer(b));
    }  // implicit barrier
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    std::array<std::uint64_t*, Sets> mine{};
    for (std::size_t s = 0; s < sets; ++s) {
      mine[s] = all[s * T + t];
      std::fill_n(mine[s], pixels, kEmpty);
    }
    draw(mine);
#pragma omp barrier
    if (T > 1) {
      const auto n = static_cast<long>(pixels);
      for (std::size_t s = 0; s < sets; ++s) {
        std::uint64_t* out = all[s * T];
#pragma omp for schedule(static)
        for (long p = 0; p < n; ++p) {
          std::uint64_t m = out[p];
          for (std::size_t k = 1; k < T; ++k) m = std::min(m, all[s * T + k][p]);
          out[p] = m;
        }
      }
    }
  }
  std::array<std::uint64_t*, Sets> merged{};
  for (std::size_t s = 0; s < sets; ++s) merged[s] = all[s * T];
  return merged;
}

/// Whether surfel i passes the filter: in every per-candidate loop of the
/// renders, so always inlined (a call per candidate cost 3 % of a frame).
[[gnu::always_inline]] inline bool passes(const SurfelMap& map, std::size_t i, SurfelFilter filter, int now) {
  switch (filter) {
    case SurfelFilter::StableActive: return map.isStable(i) && map.isActive(i, now);
    case SurfelFilter::Active: return map.isActive(i, now);
    case SurfelFilter::StableInactive: return map.isStable(i) && !map.isActive(i, now);
    case SurfelFilter::Stable: return map.isStable(i);
    case SurfelFilter::All: return true;
  }
  return true;
}

/// The point index map's projection (renderPoints, renderPointIndices):
/// projectPoint's rule (point_projection_kernel.hpp) for this pose.
detail::PointProjection pointProjection(const Pose& T_wc, const Intrinsics& K, const RenderConfig& c, int width,
                                        int height) {
  detail::PointProjection p{};
  const Eigen::Matrix3f Rcw = T_wc.linear().transpose().cast<float>();
  const Eigen::Vector3f tcw = (-T_wc.linear().transpose() * T_wc.translation()).cast<float>();
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) p.R[3 * r + k] = Rcw(r, k);
    p.t[r] = tcw[r];
  }
  p.fx = static_cast<float>(K.fx);
  p.fy = static_cast<float>(K.fy);
  p.cx = static_cast<float>(K.cx);
  p.cy = static_cast<float>(K.cy);
  p.near = static_cast<float>(c.near);
  p.far = static_cast<float>(c.far);
  p.W = width;
  p.H = height;
  return p;
}

/// Whether the projection lanes' 32-bit gather offsets (3 per surfel) reach
/// every slot of the map; larger maps (over 715 million slots) take the
/// references.
bool gathersReach(const SurfelMap& map) { return map.slots() <= static_cast<std::size_t>(INT32_MAX / 3); }

/// Draws the culled candidates by the point rule, inside a parallel region
/// (an orphaned `omp for` over blocks): per block, `select(i)` picks the
/// surfels to draw (a non-zero set mask), they are projected (in SIMD lanes
/// or by the reference), and `keep(mask, pixel, key)` z-tests each drawn one
/// with its key (centre depth over index).
template <typename Select, typename Keep>
void drawPoints(const SurfelMap& map, const detail::PointProjection& P, const std::vector<std::uint32_t>& candidates,
                bool vectorised, const Select& select, const Keep& keep) {
  constexpr long kBlock = 512;
  const auto n = static_cast<long>(candidates.size());
  const bool simd_slots = vectorised && gathersReach(map);
  // Eigen::Vector3f is three packed floats: the arrays are xyz per surfel.
  const auto* position = reinterpret_cast<const float*>(map.position.data());
  const auto* normal = reinterpret_cast<const float*>(map.normal.data());
#pragma omp for schedule(dynamic, 8) nowait
  for (long b = 0; b < (n + kBlock - 1) / kBlock; ++b) {
    std::uint32_t index[kBlock];
    std::uint8_t mask[kBlock];
    std::int32_t pixel[kBlock];
    float depth[kBlock];
    std::size_t m = 0;
    for (long k = b * kBlock; k < std::min(n, (b + 1) * kBlock); ++k) {
      const std::uint32_t i = candidates[static_cast<std::size_t>(k)];
      const std::uint8_t s = select(i);
      if (s == 0) continue;
      index[m] = i;
      mask[m++] = s;
    }
    if (simd_slots) {
      detail::projectPointsSimd(P, position, normal, index, m, pixel, depth);
    } else {
      for (std::size_t k = 0; k < m; ++k)
        pixel[k] = detail::projectPoint(P, position + 3 * std::size_t{index[k]}, normal + 3 * std::size_t{index[k]}, depth[k]);
    }
    for (std::size_t k = 0; k < m; ++k)
      if (pixel[k] >= 0) keep(mask[k], static_cast<std::size_t>(pixel[k]), pack(depth[k], index[k]));
  }
}

/// Level l from level l-1 by taking one pixel of each 2x2 block (model
/// vertices are 3D points, so no interpolation is needed).
ModelLevel subsample(const ModelLevel& src) {
  ModelLevel dst;
  const int w = src.vertex.cols / 2, h = src.vertex.rows / 2;
  dst.vertex.create(h, w, CV_32FC3);
  dst.normal.create(h, w, CV_32FC3);
  dst.depth.create(h, w, CV_32F);
  // In parallel: this ran on one thread while the others waited (perf: the
  // largest share of render()'s own time).
#pragma omp parallel for schedule(static, util::kRowChunk)
  for (int v = 0; v < h; ++v) {
    const auto* sv = src.vertex.ptr<cv::Vec3f>(2 * v);
    const auto* sn = src.normal.ptr<cv::Vec3f>(2 * v);
    const float* sd = src.depth.ptr<float>(2 * v);
    auto* dv = dst.vertex.ptr<cv::Vec3f>(v);
    auto* dn = dst.normal.ptr<cv::Vec3f>(v);
    float* dd = dst.depth.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      dv[u] = sv[2 * u];
      dn[u] = sn[2 * u];
      dd[u] = sd[2 * u];
    }
  }
  cv::resize(src.intensity, dst.intensity, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  return dst;
}

}  // namespace

SplatRenderer::SplatRenderer(const RenderConfig& config, const Intrinsics& K, int width, int height)
    : config_(config), K_(K), width_(width), height_(height) {
  // Each pixel's ray (x, y, 1), divided out once instead of per splatted pixel.
  const float fx = static_cast<float>(K_.fx), fy = static_cast<float>(K_.fy), cx = static_cast<float>(K_.cx),
              cy = static_cast<float>(K_.cy);
  ray_x_.resize(static_cast<std::size_t>(width) + detail::kRayPadding, 0.0f);  // the lanes read past the last column
  ray_y_.resize(static_cast<std::size_t>(height));
  for (int x = 0; x < width; ++x) ray_x_[static_cast<std::size_t>(x)] = (static_cast<float>(x) - cx) / fx;
  for (int y = 0; y < height; ++y) ray_y_[static_cast<std::size_t>(y)] = (static_cast<float>(y) - cy) / fy;
}

std::uint64_t* SplatRenderer::zbuffer(std::size_t k) const {
  if (k >= zbuffers_.size()) zbuffers_.resize(k + 1);
  // Padded for the splat's lanes (splat_kernel.hpp), which may rewrite keys after a row's last pixel.
  if (!zbuffers_[k])
    zbuffers_[k] = std::make_unique<std::uint64_t[]>(static_cast<std::size_t>(width_) * height_ + detail::kRayPadding);
  return zbuffers_[k].get();
}

void SplatRenderer::cull(const SurfelMap& map, const Pose& T_wc, RenderedModel& out) const {
  // The frustum as five planes (near and four sides, inward normals) plus the
  // far plane, in world coordinates; cells are tested by their bounding sphere.
  const double W = width_, H = height_;
  const Eigen::Vector3d c = T_wc.translation();
  const Eigen::Matrix3d R = T_wc.linear();
  const Eigen::Vector3d corners[4] = {R * K_.backproject(-0.5, -0.5, 1.0), R * K_.backproject(W - 0.5, -0.5, 1.0),
                                      R * K_.backproject(W - 0.5, H - 0.5, 1.0), R * K_.backproject(-0.5, H - 0.5, 1.0)};
  const Eigen::Vector3d forward = R.col(2);
  std::vector<Eigen::Vector4f> planes;
  auto add = [&](const Eigen::Vector3d& n, const Eigen::Vector3d& through) {
    const Eigen::Vector3d nn = n.normalized();
    planes.emplace_back(static_cast<float>(nn.x()), static_cast<float>(nn.y()), static_cast<float>(nn.z()),
                        static_cast<float>(-nn.dot(through)));
  };
  add(forward, c + forward * config_.near);
  add(-forward, c + forward * config_.far);
  for (int i = 0; i < 4; ++i) {
    Eigen::Vector3d n = corners[i].cross(corners[(i + 1) % 4]);
    if (n.dot(forward) < 0) n = -n;  // inward
    add(n, c);
  }
  // The candidates in memory order: the cells hand out their surfels in no
  // particular order, and reading the surfel arrays in that order costs a
  // cache miss per array and surfel. Each thread marks the surfels of the
  // cells it takes in a bit per slot (an array that stays in cache);
  // the marks are then merged and read out in slot order, each thread a
  // range of words: O(slots / 64 + candidates), in parallel.
  const std::size_t words = (map.slots() + 63) / 64;
  const std::size_t buckets = map.cellBuckets();
  const auto max_threads = static_cast<std::size_t>(omp_get_max_threads());
  if (marks_.size() < max_threads) marks_.resize(max_threads);
  mark_counts_.assign(max_threads + 1, 0);
#pragma omp parallel
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const auto nt = static_cast<std::size_t>(omp_get_num_threads());
    std::vector<std::uint64_t>& mine = marks_[t];
    mine.assign(words, 0);
    // In chunks handed out as threads come free: the cells are not spread
    // evenly over the buckets (an integer key hashes to itself).
    constexpr std::size_t kChunk = 2048;
#pragma omp for schedule(dynamic)
    for (long chunk = 0; chunk < static_cast<long>((buckets + kChunk - 1) / kChunk); ++chunk) {
      const auto first = static_cast<std::size_t>(chunk) * kChunk;
      map.markInPlanes(planes, mine.data(), first, first + kChunk);
    }
    const std::size_t w0 = words * t / nt, w1 = words * (t + 1) / nt;
    std::size_t count = 0;
    for (std::size_t w = w0; w < w1; ++w) {
      std::uint64_t bits = marks_[0][w];
      for (std::size_t k = 1; k < nt; ++k) bits |= marks_[k][w];
      marks_[0][w] = bits;
      count += static_cast<std::size_t>(__builtin_popcountll(bits));
    }
    mark_counts_[t + 1] = count;
#pragma omp barrier
#pragma omp single
    {
      for (std::size_t k = 0; k < nt; ++k) mark_counts_[k + 1] += mark_counts_[k];
      candidates_.resize(mark_counts_[nt]);
    }
    std::size_t k = mark_counts_[t];
    for (std::size_t w = w0; w < w1; ++w) {
      for (std::uint64_t bits = marks_[0][w]; bits; bits &= bits - 1) {
        candidates_[k++] = static_cast<std::uint32_t>(64 * w + static_cast<std::size_t>(__builtin_ctzll(bits)));
      }
    }
  }
  out.surfels_considered = candidates_.size();
}

RenderedModel SplatRenderer::renderPoints(const SurfelMap& map, const Pose& T_wc, SurfelFilter filter, int now,
                                          int hidden_every) const {
  const bool report_hidden = hidden_every > 0;
  const auto every = static_cast<std::uint32_t>(std::max(1, hidden_every));
  const auto share = static_cast<std::uint32_t>(((now % static_cast<int>(every)) + static_cast<int>(every)) % static_cast<int>(every));
  RenderedModel out;
  out.pose = T_wc;
  const int W = width_, H = height_;
  cull(map, T_wc, out);
  const detail::PointProjection P = pointProjection(T_wc, K_, config_, W, H);
  const Eigen::Map<const Eigen::Matrix<float, 3, 3, Eigen::RowMajor>> Rcw(P.R);
  const Eigen::Map<const Eigen::Vector3f> tcw(P.t);
  const float fx = P.fx, fy = P.fy, cx = P.cx, cy = P.cy;
  const bool vectorised = config_.simd && simd::enabled();
  // With report_hidden, each thread also lists what it draws, to find the
  // losers once the buffers are merged.
  if (report_hidden) {
    drawn_.resize(kMaxDrawThreads);
    for (std::vector<std::uint64_t>& d : drawn_) d.clear();  // a thread that draws nothing leaves its list empty
  }
  const std::uint64_t* zb = drawPerThread<1>(*this, [this](std::size_t b) { return zbuffer(b); },
                                          [&](const std::array<std::uint64_t*, 1>& z) {
    std::vector<std::uint64_t>* drawn = report_hidden ? &drawn_[static_cast<std::size_t>(omp_get_thread_num())] : nullptr;
    drawPoints(
        map, P, candidates_, vectorised,
        [&](std::uint32_t i) { return static_cast<std::uint8_t>(passes(map, i, filter, now) ? 1 : 0); },
        [&](std::uint8_t, std::size_t pixel, std::uint64_t key) {
          keepNearest(z[0][pixel], key);
          const auto slot = static_cast<std::uint32_t>(key & 0xFFFFFFFFu);
          if (drawn && slot % every == share) drawn->push_back(static_cast<std::uint64_t>(pixel) << 32 | slot);
        });
  })[0];
  if (report_hidden) {
    // The drawn surfels that are not their pixel's nearest: each thread's
    // list filtered in place, in parallel, then the lists joined in order.
#pragma omp parallel for schedule(static, 1)
    for (int t = 0; t < kMaxDrawThreads; ++t) {
      std::vector<std::uint64_t>& list = drawn_[static_cast<std::size_t>(t)];
      list.erase(std::remove_if(list.begin(), list.end(),
                                [&](std::uint64_t e) { return (zb[e >> 32] & 0xFFFFFFFFu) == (e & 0xFFFFFFFFu); }),
                 list.end());
    }
    for (const std::vector<std::uint64_t>& list : drawn_) out.hidden.insert(out.hidden.end(), list.begin(), list.end());
  }
  out.index.create(H, W, CV_32S);
  out.centre_px.create(H, W, CV_32FC2);
  out.confidence.create(H, W, CV_32F);
  out.levels[0].depth.create(H, W, CV_32F);
  out.levels[0].normal.create(H, W, CV_32FC3);
#pragma omp parallel for schedule(static, util::kRowChunk)
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      if (const std::int64_t j = surfelAhead(zb, y, x, W); j >= 0) {
        __builtin_prefetch(&map.position[static_cast<std::size_t>(j)]);
        __builtin_prefetch(&map.normal[static_cast<std::size_t>(j)]);
        __builtin_prefetch(&map.confidence[static_cast<std::size_t>(j)]);
      }
      const std::uint64_t key = zb[static_cast<std::size_t>(y * W + x)];
      if (key == kEmpty) {
        out.index.at<int>(y, x) = -1;
        out.levels[0].depth.at<float>(y, x) = 0.0f;
        out.confidence.at<float>(y, x) = 0.0f;
        out.levels[0].normal.at<cv::Vec3f>(y, x) = cv::Vec3f(kNaN, kNaN, kNaN);
        continue;
      }
      const auto bits = static_cast<std::uint32_t>(key >> 32);
      float z;
      std::memcpy(&z, &bits, sizeof z);
      const auto i = static_cast<std::uint32_t>(key & 0xFFFFFFFFu);
      out.index.at<int>(y, x) = static_cast<int>(i);
      out.levels[0].depth.at<float>(y, x) = z;
      const Eigen::Vector3f pc = Rcw * map.position[i] + tcw;
      out.centre_px.at<cv::Vec2f>(y, x) = cv::Vec2f(fx * pc.x() / pc.z() + cx, fy * pc.y() / pc.z() + cy);
      out.confidence.at<float>(y, x) = map.confidence[i];
      const Eigen::Vector3f& n = map.normal[i];
      out.levels[0].normal.at<cv::Vec3f>(y, x) = cv::Vec3f(n.x(), n.y(), n.z());
    }
  }
  return out;
}

std::array<cv::Mat, 2> SplatRenderer::renderPointIndices(const SurfelMap& map, const Pose& T_wc, SurfelFilter first,
                                                         SurfelFilter second, int now) const {
  RenderedModel culled;
  const int W = width_, H = height_;
  cull(map, T_wc, culled);
  const detail::PointProjection P = pointProjection(T_wc, K_, config_, W, H);
  const bool vectorised = config_.simd && simd::enabled();
  const std::array<std::uint64_t*, 2> zb = drawPerThread<2>(*this, [this](std::size_t b) { return zbuffer(b); },
                                                            [&](const std::array<std::uint64_t*, 2>& z) {
    drawPoints(
        map, P, candidates_, vectorised,
        [&](std::uint32_t i) {
          return static_cast<std::uint8_t>((passes(map, i, first, now) ? 1 : 0) | (passes(map, i, second, now) ? 2 : 0));
        },
        [&](std::uint8_t sets, std::size_t pixel, std::uint64_t key) {
          if (sets & 1) keepNearest(z[0][pixel], key);
          if (sets & 2) keepNearest(z[1][pixel], key);
        });
  });
  std::array<cv::Mat, 2> out{cv::Mat(H, W, CV_32S), cv::Mat(H, W, CV_32S)};
#pragma omp parallel for schedule(static, util::kRowChunk)
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const auto at = static_cast<std::size_t>(y * W + x);
      const std::uint64_t ka = zb[0][at], kb = zb[1][at];
      out[0].at<int>(y, x) = ka == kEmpty ? -1 : static_cast<int>(ka & 0xFFFFFFFFu);
      out[1].at<int>(y, x) = kb == kEmpty ? -1 : static_cast<int>(kb & 0xFFFFFFFFu);
    }
  }
  return out;
}

RenderedModel SplatRenderer::render(const SurfelMap& map, const Pose& T_wc, SurfelFilter filter, int now,
                                    bool pyramid, const cv::Mat* occluder, float occluder_margin) const {
  if (occluder && (occluder->type() != CV_32F || occluder->rows != height_ || occluder->cols != width_)) {
    throw std::invalid_argument("SplatRenderer::render: the occluder must be CV_32F at the render size");
  }
  RenderedModel out;
  out.pose = T_wc;
  const int W = width_, H = height_;
  cull(map, T_wc, out);
  const detail::PointProjection P = pointProjection(T_wc, K_, config_, W, H);
  const float max_r = static_cast<float>(config_.max_splat_radius_px);
  const auto n_cand = static_cast<long>(candidates_.size());
  const bool vectorised = config_.simd && simd::enabled();
  const bool simd_slots = vectorised && gathersReach(map);
  const auto* position = reinterpret_cast<const float*>(map.position.data());
  const auto* normal = reinterpret_cast<const float*>(map.normal.data());

  const std::uint64_t* zb = drawPerThread<1>(*this, [this](std::size_t b) { return zbuffer(b); },
                                          [&](const std::array<std::uint64_t*, 1>& zs) {
    std::uint64_t* zt = zs[0];
    // Per block of candidates: those passing the filter, their discs' boxes
    // (projectDisc, in SIMD lanes or by the reference), then their pixels.
    constexpr long kBlock = 512;
#pragma omp for schedule(dynamic, 8) nowait
    for (long b = 0; b < (n_cand + kBlock - 1) / kBlock; ++b) {
      std::uint32_t index[kBlock];
      float c[3][kBlock], n[3][kBlock];
      std::int32_t u0[kBlock], u1[kBlock], v0[kBlock], v1[kBlock];
      const detail::DiscBoxes box{{c[0], c[1], c[2]}, {n[0], n[1], n[2]}, u0, u1, v0, v1};
      std::size_t m = 0;
      for (long k = b * kBlock; k < std::min(n_cand, (b + 1) * kBlock); ++k) {
        const std::uint32_t i = candidates_[static_cast<std::size_t>(k)];
        if (passes(map, i, filter, now)) index[m++] = i;
      }
      if (simd_slots) {
        detail::projectDiscsSimd(P, max_r, position, normal, map.radius.data(), index, m, box);
      } else {
        for (std::size_t k = 0; k < m; ++k) {
          const std::size_t i = index[k];
          detail::projectDisc(P, max_r, position + 3 * i, normal + 3 * i, map.radius[i], box, k);
        }
      }
      for (std::size_t k = 0; k < m; ++k) {
        if (u0[k] > u1[k] || v0[k] > v1[k]) continue;
        const std::uint32_t i = index[k];
        const float r = map.radius[i];
        if (vectorised) {
          const float ck[3] = {c[0][k], c[1][k], c[2][k]}, nk[3] = {n[0][k], n[1][k], n[2][k]};
          detail::splatDiscSimd(ray_x_.data(), ray_y_.data(), W, u0[k], u1[k], v0[k], v1[k], ck, nk, r, i, zt);
          continue;
        }
        const Eigen::Vector3f pc(c[0][k], c[1][k], c[2][k]), nc(n[0][k], n[1][k], n[2][k]);
        for (int y = v0[k]; y <= v1[k]; ++y) {
          const float ry = ray_y_[static_cast<std::size_t>(y)];
          for (int x = u0[k]; x <= u1[k]; ++x) {
            const float rx = ray_x_[static_cast<std::size_t>(x)];
            const float z = rayDiscDepth(rx, ry, pc, nc, r);
            if (z > 0.0f) keepNearest(zt[static_cast<std::size_t>(y * W + x)], pack(z, i));
          }
        }
      }
    }
  })[0];

  out.index.create(H, W, CV_32S);
  out.instance.create(H, W, CV_32S);
  out.colour.create(H, W, CV_8UC3);
  ModelLevel& L0 = out.levels[0];
  L0.vertex.create(H, W, CV_32FC3);
  L0.normal.create(H, W, CV_32FC3);
  L0.intensity.create(H, W, CV_32F);
  L0.depth.create(H, W, CV_32F);
#pragma omp parallel for schedule(static, util::kRowChunk)
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      if (const std::int64_t j = surfelAhead(zb, y, x, W); j >= 0) {
        __builtin_prefetch(&map.colour[static_cast<std::size_t>(j)]);
        __builtin_prefetch(&map.normal[static_cast<std::size_t>(j)]);
        __builtin_prefetch(&map.instance[static_cast<std::size_t>(j)]);
      }
      std::uint64_t key = zb[static_cast<std::size_t>(y * W + x)];
      if (key != kEmpty && occluder) {
        // Hidden behind what the occluder (a measured depth) sees in front of it.
        const float d = occluder->at<float>(y, x);
        float zk;
        const auto zbits = static_cast<std::uint32_t>(key >> 32);
        std::memcpy(&zk, &zbits, sizeof zk);
        if (d > 0.0f && zk > d + occluder_margin) key = kEmpty;
      }
      if (key == kEmpty) {
        out.index.at<int>(y, x) = -1;
        out.instance.at<int>(y, x) = 0;
        out.colour.at<cv::Vec3b>(y, x) = cv::Vec3b(0, 0, 0);
        L0.vertex.at<cv::Vec3f>(y, x) = cv::Vec3f(kNaN, kNaN, kNaN);
        L0.normal.at<cv::Vec3f>(y, x) = cv::Vec3f(kNaN, kNaN, kNaN);
        L0.intensity.at<float>(y, x) = 0.0f;
        L0.depth.at<float>(y, x) = 0.0f;
        continue;
      }
      const auto i = static_cast<std::uint32_t>(key & 0xFFFFFFFFu);
      float z;
      const auto bits = static_cast<std::uint32_t>(key >> 32);
      std::memcpy(&z, &bits, sizeof z);
      out.index.at<int>(y, x) = static_cast<int>(i);
      out.instance.at<int>(y, x) = map.objectInstance(i);
      const Eigen::Vector3f& c = map.colour[i];  // RGB 0..255
      out.colour.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<std::uint8_t>(c.z()), cv::saturate_cast<std::uint8_t>(c.y()),
                                                 cv::saturate_cast<std::uint8_t>(c.x()));
      // The ray's intersection with the disc, in world coordinates.
      const double zd = z;
      const Eigen::Vector3d pc((x - K_.cx) / K_.fx * zd, (y - K_.cy) / K_.fy * zd, zd);
      const Eigen::Vector3f pw = (T_wc * pc).cast<float>();
      L0.vertex.at<cv::Vec3f>(y, x) = cv::Vec3f(pw.x(), pw.y(), pw.z());
      const Eigen::Vector3f& n = map.normal[i];
      L0.normal.at<cv::Vec3f>(y, x) = cv::Vec3f(n.x(), n.y(), n.z());
      L0.intensity.at<float>(y, x) = (0.299f * c.x() + 0.587f * c.y() + 0.114f * c.z()) * (1.0f / 255.0f);
      L0.depth.at<float>(y, x) = z;
    }
  }
  if (pyramid) {
    for (int l = 1; l < preprocess::kLevels; ++l) out.levels[static_cast<std::size_t>(l)] = subsample(out.levels[static_cast<std::size_t>(l - 1)]);
    for (auto& L : out.levels) preprocess::gradients(L.intensity, L.grad_x, L.grad_y);
  }
  return out;
}

}  // namespace instamap::map
