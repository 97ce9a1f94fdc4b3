// Kernel timings on a 640x480 frame of the built-in synthetic scene:
// bilateral filter, pyramid, splatting, one Gauss-Newton iteration, fusion.
// Run: build/release/bench/instamap_bench_kernels [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include <opencv2/imgproc.hpp>

#include "instamap/loop/deformation_graph.hpp"
#include "instamap/map/splat_renderer.hpp"
#include "instamap/map/surfel_fusion.hpp"
#include "instamap/pipeline/config.hpp"
#include "instamap/preprocess/frame_preprocessor.hpp"
#include "instamap/synth/camera_path.hpp"
#include "instamap/synth/renderer.hpp"
#include "instamap/synth/sequence_writer.hpp"
#include "instamap/tracking/colour_registration.hpp"
#include "instamap/tracking/joint_tracker.hpp"
#include "instamap/tracking/rgb_features.hpp"
#include "instamap/util/simd.hpp"
#include "instamap/synth/detector_sim.hpp"
#include "instamap/semantics/boundary_refinement.hpp"
#include "instamap/semantics/instance_fusion.hpp"
#include "instamap/semantics/label_islands.hpp"
#include "instamap/semantics/instance_export.hpp"
#include "instamap/semantics/mask_depth_gate.hpp"

using namespace instamap;

namespace {

/// Two consecutive frames and a map built from the first ten.
struct Fixture {
  pipeline::MapperConfig cfg;
  Intrinsics K = synth::syntheticIntrinsics(640, 480);
  preprocess::FramePreprocessor pre{cfg.preprocess, K, 5000.0};
  synth::RenderedFrame raw;
  preprocess::FramePyramid frame;
  map::SurfelMap surfels{cfg.map};
  map::SplatRenderer renderer{cfg.render, K, 640, 480};
  map::SurfelFusion fusion{cfg.fusion};
  Pose pose;
  Fixture() {
    const synth::Scene scene = synth::makeDefaultScene();
    synth::RenderConfig rc;
    rc.K = K;
    for (int i = 0; i < 12; ++i) {
      const Pose T = synth::cameraPose({}, i / 30.0);
      raw = synth::render(scene, T, rc, static_cast<std::uint64_t>(i));
      frame = pre.process(raw.rgb, raw.depth);
      if (i < 11) {
        const auto index = renderer.renderPoints(surfels, T, map::SurfelFilter::Active, i);
        fusion.fuse(surfels, frame, index, T, i);
      }
      pose = T;
    }
  }
};

Fixture& fixture() {
  static Fixture f;  // benchmark-local; built once
  return f;
}

void BM_BilateralFilter(benchmark::State& state) {
  auto& f = fixture();
  const cv::Mat d = preprocess::depthToMetres(f.raw.depth, 5000.0, 0.3, 3.0);
  preprocess::PreprocessConfig c = f.cfg.preprocess;
  c.simd = state.range(0) != 0;  // 0: the scalar reference
  for (auto _ : state) benchmark::DoNotOptimize(preprocess::bilateralFilterDepth(d, c));
}
BENCHMARK(BM_BilateralFilter)->Arg(0)->Arg(1)->ArgName("simd")->Unit(benchmark::kMillisecond);

/// The pyramid's geometry: for each of the three levels, the raw and the
/// filtered depth's vertex maps and the normals of the filtered one (the
/// levels' depths made beforehand, as the preprocessor's 2x2 averages).
void BM_Pyramid(benchmark::State& state) {
  auto& f = fixture();
  const bool simd = state.range(0) != 0;
  std::array<cv::Mat, preprocess::kLevels> raw, filtered;
  raw[0] = preprocess::depthToMetres(f.raw.depth, 5000.0, 0.3, 3.0);
  filtered[0] = preprocess::bilateralFilterDepth(raw[0], f.cfg.preprocess);
  const auto gate = static_cast<float>(f.cfg.preprocess.pyramid_depth_gate);
  for (std::size_t l = 1; l < raw.size(); ++l) {
    raw[l] = preprocess::downsampleDepth(raw[l - 1], gate);
    filtered[l] = preprocess::downsampleDepth(filtered[l - 1], gate);
  }
  for (auto _ : state) {
    for (std::size_t l = 0; l < raw.size(); ++l) {
      const Intrinsics K = f.K.scaled(static_cast<int>(l));
      benchmark::DoNotOptimize(preprocess::vertexMap(raw[l], K, simd));
      benchmark::DoNotOptimize(preprocess::normalMap(preprocess::vertexMap(filtered[l], K, simd), simd));
    }
  }
}
BENCHMARK(BM_Pyramid)->Arg(0)->Arg(1)->ArgName("simd")->Unit(benchmark::kMillisecond);

void BM_Preprocess(benchmark::State& state) {
  auto& f = fixture();
  preprocess::PreprocessConfig c = f.cfg.preprocess;
  c.simd = state.range(0) != 0;
  const preprocess::FramePreprocessor pre(c, f.K, 5000.0);
  for (auto _ : state) benchmark::DoNotOptimize(pre.process(f.raw.rgb, f.raw.depth));
}
BENCHMARK(BM_Preprocess)->Arg(0)->Arg(1)->ArgName("simd")->Unit(benchmark::kMillisecond);

void BM_SplatPrediction(benchmark::State& state) {
  auto& f = fixture();
  map::RenderConfig c = pipeline::MapperConfig{}.render;
  c.simd = state.range(0) != 0;
  const map::SplatRenderer renderer(c, f.K, 640, 480);
  for (auto _ : state)
    benchmark::DoNotOptimize(renderer.render(f.surfels, f.pose, map::SurfelFilter::Active, 11, true));
  state.counters["surfels"] = static_cast<double>(f.surfels.size());
}
BENCHMARK(BM_SplatPrediction)->Arg(0)->Arg(1)->ArgName("simd")->Unit(benchmark::kMillisecond);

/// SurfelMap::reorder on the fixture's map as fusion left it (its spare
/// arrays warm from the iteration before, as in a run).
void BM_SurfelMapReorder(benchmark::State& state) {
  auto& f = fixture();
  map::SurfelMap m = f.surfels;
  for (auto _ : state) {
    state.PauseTiming();
    m = f.surfels;  // the copy keeps m's spare arrays
    state.ResumeTiming();
    m.reorder();
    benchmark::ClobberMemory();
  }
  state.counters["surfels"] = static_cast<double>(f.surfels.size());
  state.counters["slots"] = static_cast<double>(f.surfels.slots());
}
BENCHMARK(BM_SurfelMapReorder)->Unit(benchmark::kMillisecond);

void BM_PointIndexMap(benchmark::State& state) {
  auto& f = fixture();
  map::RenderConfig c = pipeline::MapperConfig{}.render;
  c.simd = state.range(0) != 0;  // the centres' projection in SIMD lanes
  const map::SplatRenderer renderer(c, f.K, 640, 480);
  for (auto _ : state) benchmark::DoNotOptimize(renderer.renderPoints(f.surfels, f.pose, map::SurfelFilter::Active, 11));
  state.counters["surfels"] = static_cast<double>(f.surfels.size());
}
BENCHMARK(BM_PointIndexMap)->Arg(0)->Arg(1)->ArgName("simd")->Unit(benchmark::kMillisecond);

void BM_GaussNewtonIterationLevel0(benchmark::State& state) {
  auto& f = fixture();
  const auto model = f.renderer.render(f.surfels, f.pose, map::SurfelFilter::Active, 11, true);
  tracking::TrackerConfig tc = f.cfg.tracker;
  tc.simd = state.range(1) != 0;  // 0: the double reference (the scalar column)
  tracking::JointTracker tracker(tc);
  const double w = state.range(0) ? 0.01 : 0.0;
  for (auto _ : state) {
    Eigen::Matrix<double, 6, 6> A;
    Eigen::Matrix<double, 6, 1> b;
    std::size_t ni, nr;
    double si, sr;
    tracker.buildSystem(f.frame.levels[0], model.levels[0], model.pose, f.pose, w, 0.05, A, b, ni, nr, si, sr);
    benchmark::DoNotOptimize(A);
  }
}
BENCHMARK(BM_GaussNewtonIterationLevel0)->ArgsProduct({{0, 1}, {0, 1}})->ArgNames({"rgb", "simd"})->Unit(benchmark::kMillisecond);

void BM_Fusion(benchmark::State& state) {
  auto& f = fixture();
  map::FusionConfig c = f.fusion.config();
  c.simd = state.range(0) != 0;
  const map::SurfelFusion fusion(c);
  for (auto _ : state) {
    state.PauseTiming();
    map::SurfelMap copy = f.surfels;
    state.ResumeTiming();
    const auto index = f.renderer.renderPoints(copy, f.pose, map::SurfelFilter::Active, 11);
    benchmark::DoNotOptimize(fusion.fuse(copy, f.frame, index, f.pose, 11));
  }
}
BENCHMARK(BM_Fusion)->Arg(0)->Arg(1)->ArgName("simd")->Unit(benchmark::kMillisecond);

/// Fusion's pass 1 alone (the association over the index map's 3x3 windows).
void BM_FusionAssociation(benchmark::State& state) {
  auto& f = fixture();
  const auto index = f.renderer.renderPoints(f.surfels, f.pose, map::SurfelFilter::Active, 11);
  const map::AssociationPlanes p =
      map::associationPlanes(f.frame, index, f.pose, f.fusion.config(), f.surfels.stableConfidence());
  std::size_t matched = 0;
  for (auto _ : state) {
    const auto m = map::associateImage(p, state.range(0) != 0);
    matched = 0;
    for (const auto& x : m) matched += x.best >= 0;
    benchmark::DoNotOptimize(matched);
  }
  state.counters["matched"] = static_cast<double>(matched);
}
BENCHMARK(BM_FusionAssociation)->Arg(0)->Arg(1)->ArgName("simd")->Unit(benchmark::kMillisecond);

void BM_RgbWeightFeatures(benchmark::State& state) {
  auto& f = fixture();
  for (auto _ : state) benchmark::DoNotOptimize(tracking::frameFeatures(f.raw.rgb, f.raw.depth));
}
BENCHMARK(BM_RgbWeightFeatures)->Unit(benchmark::kMillisecond);

/// The colour registration test of one frame (pipeline.colour_check, every
/// colour_check_interval frames) at pyramid level 1.
void BM_ColourRegistration(benchmark::State& state) {
  auto& f = fixture();
  const auto& L = f.frame.levels[1];
  tracking::RegistrationTest t;
  for (auto _ : state) {
    t = tracking::registrationTest(L.grad_x, L.grad_y, L.depth, {});
    benchmark::DoNotOptimize(t.score);
  }
  state.counters["quadrants"] = t.quadrants;
}
BENCHMARK(BM_ColourRegistration)->Unit(benchmark::kMillisecond);

/// The semantic work a frame adds besides fusion, for the frame's simulated
/// detections: its depth edges (mask_depth_gate), association, per-pixel
/// semantics and boundary refinement. Arg simd: the SIMD rows of the depth
/// edges and of the masks' per-pixel maximum (0: their scalar references;
/// the label map, the overlap counts and the refinement have no SIMD path).
void BM_Semantics(benchmark::State& state) {
  auto& f = fixture();
  const bool simd = state.range(0) != 0;
  const synth::Scene scene = synth::makeDefaultScene();
  const auto det = synth::simulateDetections(f.raw.labels, scene.instance_class, scene.classes, {}, 3);
  const auto index = f.renderer.renderPoints(f.surfels, f.pose, map::SurfelFilter::Active, 11);
  semantics::InstanceFusionConfig fc;
  fc.simd = simd;
  semantics::MaskDepthGateConfig gc;
  gc.simd = simd;
  const semantics::InstanceFusion fusion(fc);
  const semantics::BoundaryRefiner refiner;
  for (auto _ : state) {
    state.PauseTiming();
    map::SurfelMap copy = f.surfels;
    semantics::InstanceTable table;
    state.ResumeTiming();
    benchmark::DoNotOptimize(semantics::recordDepthEdges(f.raw.depth, 5000.0, f.frame.filtered_depth, gc).pixels());
    const auto r = fusion.apply(det, semantics::labelIndexMap(copy, index), 11, table);
    benchmark::DoNotOptimize(refiner.apply(copy, index, r.pixels));
  }
  state.counters["detections"] = static_cast<double>(det.instances.size());
}
BENCHMARK(BM_Semantics)->Arg(0)->Arg(1)->ArgName("simd")->Unit(benchmark::kMillisecond);

/// The frame's per-pixel semantics from its simulated detections' masks
/// (pixelSemantics: the largest mask byte and its instance per pixel). Arg
/// simd: the SIMD rows (0: the scalar reference).
void BM_PixelSemantics(benchmark::State& state) {
  auto& f = fixture();
  const synth::Scene scene = synth::makeDefaultScene();
  const auto det = synth::simulateDetections(f.raw.labels, scene.instance_class, scene.classes, {}, 3);
  std::vector<cv::Mat> masks;
  std::vector<int> ids;
  for (const auto& d : det.instances) {
    masks.push_back(d.mask);
    ids.push_back(static_cast<int>(ids.size()) + 1);
  }
  std::vector<cv::Rect> boxes;
  for (const cv::Mat& m : masks) boxes.push_back(cv::boundingRect(m));
  std::size_t pixels = 0;
  for (const cv::Rect& b : boxes) pixels += static_cast<std::size_t>(b.area());
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        semantics::pixelSemantics(masks, ids, 0.5, f.raw.labels.size(), &boxes, state.range(0) != 0).instance.data);
  }
  state.counters["box_pixels"] = static_cast<double>(pixels);
}
BENCHMARK(BM_PixelSemantics)->Arg(0)->Arg(1)->ArgName("simd")->Unit(benchmark::kMillisecond);

/// One label-island pass (semantics.islands) over the fixture's map with
/// every surfel confirmed and labelled with the object its centre projects
/// to in the last frame's ground truth (the pass runs every
/// semantics.islands_interval frames).
void BM_LabelIslands(benchmark::State& state) {
  auto& f = fixture();
  map::SurfelMap labelled = f.surfels;
  const Pose Tcw = f.pose.inverse();
  const Intrinsics& K = f.K;
  for (std::size_t i = 0; i < labelled.slots(); ++i) {
    if (!labelled.alive[i]) continue;
    labelled.confidence[i] = 2.0f * labelled.stableConfidence();
    const Eigen::Vector3d p = Tcw * labelled.position[i].cast<double>();
    const int u = static_cast<int>(std::lround(K.fx * p.x() / p.z() + K.cx));
    const int v = static_cast<int>(std::lround(K.fy * p.y() / p.z() + K.cy));
    if (p.z() <= 0.0 || u < 0 || v < 0 || u >= f.raw.labels.cols || v >= f.raw.labels.rows) continue;
    labelled.instance[i] = f.raw.labels.at<std::uint16_t>(v, u);
    labelled.p_object[i] = labelled.instance[i] != 0 ? 1.0f : 0.0f;
  }
  semantics::LabelIslandStats stats;
  for (auto _ : state) {
    state.PauseTiming();
    map::SurfelMap copy = labelled;
    state.ResumeTiming();
    stats = semantics::clearLabelIslands(copy, {});
    benchmark::DoNotOptimize(stats);
  }
  state.counters["object_surfels"] = static_cast<double>(stats.surfels);
  state.counters["pieces"] = static_cast<double>(stats.pieces);
  state.counters["surfels"] = static_cast<double>(labelled.size());
}
BENCHMARK(BM_LabelIslands)->Unit(benchmark::kMillisecond);

/// The exported masks' depth gate (semantics.mask_depth_gate): recording a
/// frame's depth edges (every frame, in the semantic step) and gating the
/// reprojected mask of the fixture's map with them (once per frame at export).
void BM_MaskDepthEdges(benchmark::State& state) {
  auto& f = fixture();
  semantics::DepthEdges e;
  semantics::MaskDepthGateConfig gc;
  gc.simd = state.range(0) != 0;
  for (auto _ : state) {
    e = semantics::recordDepthEdges(f.raw.depth, 5000.0, f.frame.filtered_depth, gc);
    benchmark::DoNotOptimize(e.depth.data());
  }
  state.counters["recorded_share"] = static_cast<double>(e.pixels()) / static_cast<double>(f.raw.depth.total());
  state.counters["bytes"] = static_cast<double>(e.bytes());
}
BENCHMARK(BM_MaskDepthEdges)->Arg(0)->Arg(1)->ArgName("simd")->Unit(benchmark::kMillisecond);

void BM_MaskDepthGate(benchmark::State& state) {
  auto& f = fixture();
  const semantics::DepthEdges e = semantics::recordDepthEdges(f.raw.depth, 5000.0, f.frame.filtered_depth, {});
  const map::RenderedModel m = f.renderer.render(f.surfels, f.pose, map::SurfelFilter::All, 12, false);
  cv::Mat mask(m.index.size(), CV_16U);
  std::size_t changed = 0;
  for (auto _ : state) {
    state.PauseTiming();
    mask.setTo(0);
    mask.setTo(1, m.index >= 0);
    state.ResumeTiming();
    changed = semantics::gateMaskByDepth(mask, m.levels[0].depth, e, {});
    benchmark::DoNotOptimize(changed);
  }
  state.counters["relabelled"] = static_cast<double>(changed);
}
BENCHMARK(BM_MaskDepthGate)->Unit(benchmark::kMillisecond);

// Loop closure (issue 12): a deformation graph of a 7-Scenes-sized map
// (1.5 M surfels: 300 nodes) along a 600-frame path, 1400 constraints (a
// 16-pixel grid of a 640x480 frame and its pins): the solve, and binding and
// deforming 1 M surfels.
struct LoopGraph {
  loop::DeformationGraph g;
  std::vector<loop::DeformationConstraint> cons;
  explicit LoopGraph(int nodes = 300) {
    std::vector<Eigen::Vector3d> p;
    std::vector<std::int32_t> t;
    for (int i = 0; i < nodes; ++i) {
      const double a = 2.0 * M_PI * i / nodes;
      p.emplace_back(2.0 * std::cos(a) + 0.3 * std::sin(7.0 * a), 2.0 * std::sin(a), 0.5 * std::sin(3.0 * a));
      t.push_back(600 * i / nodes);
    }
    g.build(p, t);
    for (int i = 0; i < 1400; ++i) {
      loop::DeformationConstraint c;
      const bool pin = i % 2 == 1;
      const double a = 2.0 * M_PI * (pin ? 0.02 : 0.98) + 0.001 * i;
      c.source = Eigen::Vector3d(2.0 * std::cos(a), 2.0 * std::sin(a), 0.0);
      c.target = pin ? c.source : c.source + Eigen::Vector3d(0.03, -0.02, 0.01);
      c.binding = g.bind(c.source, pin ? 10 : 590);
      cons.push_back(c);
    }
  }
};

static void BM_DeformationGraphSolve(benchmark::State& state) {
  for (auto _ : state) {
    LoopGraph l(static_cast<int>(state.range(0)));
    benchmark::DoNotOptimize(l.g.optimise(l.cons));
  }
}
BENCHMARK(BM_DeformationGraphSolve)->Arg(300)->Arg(600)->Unit(benchmark::kMillisecond);

static void BM_DeformationGraphApply(benchmark::State& state) {
  LoopGraph l;
  l.g.optimise(l.cons);
  // A million surfels (positions, normals, times) bound and deformed as the
  // loop closure's apply step does.
  std::vector<Eigen::Vector3f> pts(1'000'000), normals(pts.size());
  std::vector<std::int32_t> times(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double a = 2.0 * M_PI * static_cast<double>(i) / static_cast<double>(pts.size());
    pts[i] = Eigen::Vector3f(static_cast<float>(2.0 * std::cos(a)), static_cast<float>(2.0 * std::sin(a)), 0.1f);
    normals[i] = Eigen::Vector3f(static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 0.0f);
    times[i] = static_cast<std::int32_t>(600 * i / pts.size());
  }
  for (auto _ : state) {
    state.PauseTiming();
    std::vector<Eigen::Vector3f> p = pts, n = normals;
    state.ResumeTiming();
    // In batches of 256, bound by bindMany() (SIMD search; bind() one by
    // one with INSTAMAP_SIMD=scalar), as the apply step binds them.
    const long S = static_cast<long>(p.size());
#pragma omp parallel
    {
      std::array<loop::NodeBinding, 256> b;
      std::array<std::uint32_t, 256> index;
#pragma omp for schedule(static, 16)
      for (long b0 = 0; b0 < S; b0 += 256) {
        const std::size_t m = static_cast<std::size_t>(std::min(256L, S - b0));
        for (std::size_t q = 0; q < m; ++q) index[q] = static_cast<std::uint32_t>(b0) + static_cast<std::uint32_t>(q);
        l.g.bindMany(p.front().data(), times.data(), p.size(), index.data(), m, b.data());
        for (std::size_t q = 0; q < m; ++q) l.g.deformSurfel(p[index[q]], n[index[q]], b[q]);
      }
    }
    benchmark::DoNotOptimize(p.data());
    benchmark::DoNotOptimize(n.data());
  }
}
BENCHMARK(BM_DeformationGraphApply)->Unit(benchmark::kMillisecond);

// The search alone: a million surfels bound (bindMany in batches of 256).
static void BM_DeformationGraphBind(benchmark::State& state) {
  LoopGraph l;
  std::vector<float> xyz;
  std::vector<std::int32_t> times;
  const std::size_t S = 1'000'000;
  for (std::size_t i = 0; i < S; ++i) {
    const double a = 2.0 * M_PI * static_cast<double>(i) / static_cast<double>(S);
    xyz.insert(xyz.end(), {static_cast<float>(2.0 * std::cos(a)), static_cast<float>(2.0 * std::sin(a)), 0.1f});
    times.push_back(static_cast<std::int32_t>(600 * i / S));
  }
  std::vector<std::uint32_t> index(S);
  std::iota(index.begin(), index.end(), 0u);
  std::vector<loop::NodeBinding> b(S);
  for (auto _ : state) {
#pragma omp parallel for schedule(static, 16)
    for (long b0 = 0; b0 < static_cast<long>(S); b0 += 256) {
      const auto q = static_cast<std::size_t>(b0);
      l.g.bindMany(xyz.data(), times.data(), S, index.data() + q, std::min<std::size_t>(256, S - q), b.data() + q);
    }
    benchmark::DoNotOptimize(b.data());
  }
}
BENCHMARK(BM_DeformationGraphBind)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
#ifdef __GLIBC__
  mallopt(M_MMAP_THRESHOLD, 256 << 20);  // as the instamap CLI does
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
  benchmark::Initialize(&argc, argv);
  benchmark::AddCustomContext("simd_target", simd::dispatchedTarget());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
