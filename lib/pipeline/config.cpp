#include "instamap/pipeline/config.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "instamap/core/error.hpp"

namespace instamap::pipeline {
namespace {

/// The valid values of a numeric parameter: lo..hi, either end open.
struct Range {
  double lo, hi;
  bool lo_open = false, hi_open = false;
  bool contains(double x) const {
    return std::isfinite(x) && (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
  }
  std::string text() const {
    std::ostringstream s;
    s << (lo_open ? '(' : '[') << lo << ", " << hi << (hi_open ? ')' : ']');
    return s.str();
  }
};

/// One visitor interface for writing, reading, checking and describing fields.
struct Visitor {
  virtual ~Visitor() = default;
  virtual void section(const char* name) = 0;
  virtual void field(const char* name, double& v, const char* help, Range r) = 0;
  virtual void field(const char* name, int& v, const char* help, Range r) = 0;
  virtual void field(const char* name, bool& v, const char* help) = 0;
  virtual void field(const char* name, std::size_t& v, const char* help, Range r) = 0;
  void field(const char* name, std::array<int, 3>& v, const char* help, Range r) {
    // Exposed as three fields: finest, middle, coarsest level.
    const std::string base(name);
    const std::string n0 = base + "_level0", n1 = base + "_level1", n2 = base + "_level2";
    const std::string h = std::string(help);
    field(n0.c_str(), v[0], (h + " (level 0, finest)").c_str(), r);
    field(n1.c_str(), v[1], (h + " (level 1)").c_str(), r);
    field(n2.c_str(), v[2], (h + " (level 2, coarsest)").c_str(), r);
  }
};

void visitAll(Visitor& v, MapperConfig& c) {
  v.section("preprocess");
  auto& p = c.preprocess;
  v.field("min_depth", p.min_depth, "metres; closer depth is invalid", {0, 20});
  v.field("max_depth", p.max_depth, "metres; depth cutoff", {0, 50, true});
  v.field("bilateral_radius", p.bilateral_radius, "bilateral filter half window (pixels)", {0, 10});
  v.field("bilateral_sigma_space", p.bilateral_sigma_space, "bilateral spatial sigma (pixels)", {0, 100, true});
  v.field("bilateral_sigma_depth", p.bilateral_sigma_depth, "bilateral range sigma (metres)", {0, 1, true});
  v.field("pyramid_depth_gate", p.pyramid_depth_gate, "metres; depth downsampling ignores block members farther than this", {0, 1, true});
  v.field("simd", p.simd, "SIMD bilateral filter and pyramid vertex/normal maps (false: the scalar references; "
          "INSTAMAP_SIMD=scalar forces them everywhere)");

  v.section("map");
  auto& m = c.map;
  v.field("capacity", m.capacity, "maximum number of surfels", {1, 1e9});
  v.field("cell_size", m.cell_size, "spatial index cell edge (metres)", {0.01, 10});
  v.field("stable_confidence", m.stable_confidence, "c_stable: surfels above this confidence are stable", {0, 1e6, true});
  v.field("unstable_timeout", m.unstable_timeout, "frames an unstable surfel may go without an update", {1, 1e6});
  v.field("single_observation_timeout", m.single_observation_timeout,
          "... and one observed only once (taken as unstable_timeout when larger)", {1, 1e6});
  v.field("active_window", m.active_window, "delta_t: surfels not updated for this many frames are inactive (object surfels never)", {1, 1e9});
  v.field("reorder_interval", m.reorder_interval, "frames between layouts of the surfels in spatial order (cheaper scattered reads in rendering and fusion; slot indices change; 0: never)", {0, 1e6});
  v.field("reorder_incremental", m.reorder_incremental, "lay the surfels out a share per frame (1/reorder_interval of the slots, in turn; no 40-150 ms frame at 1.5 M surfels and no spare copy of the arrays, but scattered reads slower: 30 % slower frames at 1 thread on 7-Scenes) instead of all of them every reorder_interval frames");
  v.field("preallocate", m.preallocate, "reserve the surfel arrays for capacity surfels at the start (address space; memory is used as surfels are added), so that they are never copied to grow mid-run");
  v.field("object_probability", m.object_probability, "a labelled surfel belongs to its instance when its averaged p_o reaches this (or refinement assigned it)", {0, 1, true});

  v.section("render");
  auto& r = c.render;
  v.field("near", r.near, "metres", {0, 10, true});
  v.field("far", r.far, "metres; frustum culling distance", {0, 100, true});
  v.field("max_splat_radius_px", r.max_splat_radius_px, "largest projected disc radius (pixels)", {1, 64});
  v.field("simd", r.simd, "SIMD projection, ray-disc and depth tests of the splatted discs and SIMD projection of the point index maps' surfel centres (false: the scalar references)");

  v.section("tracker");
  auto& t = c.tracker;
  v.field("iterations", t.iterations, "Gauss-Newton iterations", {0, 100});
  v.field("icp_max_distance", t.icp_max_distance, "metres; ICP pairs farther apart are rejected", {0, 10, true});
  v.field("icp_max_angle_deg", t.icp_max_angle_deg, "degrees; ICP pairs with normals further apart are rejected", {0, 180, true});
  v.field("rgb_min_gradient", t.rgb_min_gradient, "intensity per pixel; weaker model gradients do not count", {0, 10});
  v.field("rgb_depth_gate", t.rgb_depth_gate, "metres; photometric pairs whose depths differ more are occluded", {0, 10, true});
  v.field("rgb_huber_k", t.rgb_huber_k, "Huber threshold in RMS units of the photometric residual", {0, 100, true});
  v.field("rgb_initial_sigma", t.rgb_initial_sigma, "photometric RMS assumed before the first iteration", {0, 10, true});
  v.field("min_inlier_fraction", t.min_inlier_fraction, "share of level-0 pixels that must be ICP inliers", {0, 1});
  v.field("max_translation", t.max_translation, "metres per frame; larger steps mark the frame lost", {0, 100, true});
  v.field("max_rotation_deg", t.max_rotation_deg, "degrees per frame; larger steps mark the frame lost", {0, 180, true});
  v.field("convergence", t.convergence, "a level stops when |xi| falls below this", {0, 1});
  v.field("stall_ratio", t.stall_ratio,
          "a level also stops when |xi| is below stall_below and at least this times the level's previous one (the "
          "updates level off; 0: never)", {0, 1});
  v.field("stall_below", t.stall_below, "see stall_ratio", {0, 1});
  v.field("simd", t.simd, "SIMD Gauss-Newton rows in float lanes, summed in double (false: the double reference)");
  v.field("behind_margin", t.behind_margin,
          "free-space check of the result: a live point lies behind the model when farther than the model's depth by this "
          "fraction of it (level 1)", {0, 1});

  v.section("fusion");
  auto& f = c.fusion;
  v.field("confidence_sigma", f.confidence_sigma, "sigma of the radial measurement confidence", {0, 100, true});
  v.field("depth_window", f.depth_window, "metres; association depth window ...", {0, 1});
  v.field("depth_window_quadratic", f.depth_window_quadratic, "... plus this times depth^2", {0, 1});
  v.field("normal_angle_deg", f.normal_angle_deg, "degrees; association normal window", {0, 180, true});
  v.field("max_radius_growth", f.max_radius_growth, "skip the geometric update when the new radius exceeds this times the old", {1, 100});
  v.field("min_incidence_cos", f.min_incidence_cos, "radius clamp at grazing angles", {0, 1, true});
  v.field("max_radius", f.max_radius, "metres", {0, 1, true});
  v.field("free_space_removal", f.free_space_removal, "remove unstable surfels seen through");
  v.field("merge_redundant", f.merge_redundant, "merge unstable surfels into coinciding stable ones");
  v.field("merge_distance", f.merge_distance, "... closer than this times the stable surfel's radius", {0, 10});
  v.field("merge_layers", f.merge_layers,
          "fold a stable surfel hidden behind a stable one of its instance into it (centre inside its disc, normals within normal_angle_deg)");
  v.field("layer_check_interval", f.layer_check_interval, "frames between two checks of a surfel for merge_layers (a share of the slots per frame)", {1, 1000});
  v.field("label_vote", f.label_vote, "instance labels change by majority vote (false: the latest mask's label wins)");
  v.field("simd", f.simd, "SIMD association (3x3 windows of the index map; false: the scalar reference)");

  v.section("pipeline");
  auto& q = c.pipeline;
  v.field("rgb_weight", q.rgb_weight, "constant photometric weight w_rgb", {0, 1e6});
  v.field("min_stable_coverage", q.min_stable_coverage, "predict from all active surfels when stable ones cover less than this share", {0, 1});
  v.field("constant_velocity", q.constant_velocity, "initial guess from the last inter-frame motion");
  v.field("motion_prior", q.motion_prior,
          "the guess extrapolates the last motion only along directions its data pinned down: shrunk by (A + L)^-1 A, "
          "L this share of the tracker information's mean (0 = plain constant velocity)", {0, 1e6});
  auto& cc = q.colour_check;
  v.field("colour_check", cc.enabled,
          "scale w_rgb down when the colour is not registered to the depth: the colour gradient at depth edges peaks "
          "away from them (tracking/colour_registration.hpp)");
  v.field("colour_check_interval", cc.interval, "frames between registration tests", {1, 10000});
  v.field("colour_check_level", cc.level, "pyramid level tested (0 finest)", {0, 2});
  v.field("colour_check_search_px", cc.search_px, "offsets searched, pixels of that level", {1, 32});
  v.field("colour_check_depth_step", cc.depth_step, "a depth edge: neighbours differing by more than this share of the nearer depth", {0, 1, true});
  v.field("colour_check_min_peak_contrast", cc.min_peak_contrast,
          "an image quadrant counts when its best offset's mean gradient beats the offsets' mean by this factor", {1, 10});
  v.field("colour_check_window", cc.window, "tests in the running median", {1, 1000});
  v.field("colour_check_min_tests", cc.min_tests, "tests before w_rgb changes", {1, 1000});
  v.field("colour_registered_above", cc.registered_above, "median score at or above this: the full w_rgb", {0, 1, true});
  v.field("colour_unregistered_below", cc.unregistered_below,
          "median score at or below this: w_rgb 0 (linear between; must be less than colour_registered_above)", {0, 1});

  v.section("semantics");
  auto& a = c.semantics.association;
  v.field("overlap_threshold", a.overlap_threshold, "a mask joins the instance with the largest U = |M and M^| / |M^| above this", {0, 1, false, true});
  v.field("mask_threshold", a.mask_threshold, "soft-mask probability above which a pixel is in the mask", {0, 1, false, true});
  v.field("min_score", a.min_score, "detections scoring less are ignored", {0, 1});
  v.field("min_mask_pixels", a.min_mask_pixels, "masks with fewer pixels join no instance", {1, 1e9});
  v.field("extent_association", a.extent_association,
          "also associate masks with each instance's 3D footprint (far sides, fragments; false = the paper's rule only)");
  v.field("extent_threshold", a.extent_threshold,
          "E: share of a mask explained by an instance's footprint at a consistent depth to join it without U", {0, 1, true});
  v.field("merge_inside", a.merge_inside,
          "an instance of the mask's class lying this much inside a mask joined by another merges into it", {0, 1, true});
  v.field("skip_missed_frames", a.skip_missed_frames,
          "p_o ignores frames that did not detect the surfel's instance at all (false = the paper's average)");
  v.field("skip_missed_after", a.skip_missed_after,
          "... once the instance has this many observations (before: misses count, so false positives fade)", {1, 1e6});
  v.field("simd", a.simd, "SIMD per-pixel maximum of the detections' masks (false: the scalar reference)");
  v.field("outline", a.outline.enabled,
          "move each mask's outline to the geometry: cut where its core cannot reach over a continuous surface, "
          "grow up to outline_grow_px beyond it where it can");
  v.field("outline_grow_px", a.outline.grow_px, "how far beyond the mask the outline may reach (0 = only cut)",
          {0, 64});
  v.field("outline_depth_step", a.outline.depth_step,
          "neighbours further than this off each other's tangent plane are across a depth edge (metres at 1 m, times z^2 beyond)",
          {0, 1, true});
  v.field("outline_crease_deg", a.outline.crease_deg, "a larger normal change (over outline_crease_reach_px) is a crease",
          {0, 180, true});
  v.field("outline_edge_incidence_deg", a.outline.edge_incidence_deg,
          "a step along the line of sight steeper than a surface seen at this incidence is a depth edge, whatever the "
          "normals (90 = off)",
          {45.0, 90.0});
  v.field("outline_convex_passes", a.outline.convex_passes,
          "convex creases do not stop the outline beyond the mask either (inside it they never do: a box's edges)");
  v.field("outline_crease_reach_px", a.outline.crease_reach_px,
          "a step's new normal is compared with the one this many pixels behind (smoothed creases turn gradually)",
          {1, 16});
  v.field("outline_core_px", a.outline.core_erosion_px, "seed: the mask eroded by this many pixels", {0, 64});
  v.field("extent_cell_px", a.extent.cell_px, "footprint grid cell (pixels)", {1, 64});
  v.field("extent_depth_margin", a.extent.depth_margin, "metres beyond an instance's depth range that still count",
          {0, 1});
  auto& mg = c.semantics.mask_gate;
  v.field("mask_depth_gate", mg.enabled,
          "exported masks: a pixel where the rendered surface is not the one the frame measured (a disc overhanging a "
          "silhouette) takes the label of the measured one (false = the plain reprojection)");
  v.field("mask_gate_radius_px", mg.radius_px,
          "... looked for within this many pixels; frames keep their depth only this close to a depth edge", {1, 8});
  v.field("mask_gate_depth_sigmas", mg.depth_sigmas,
          "a rendered and a measured depth are the same surface within this many sigma of the axial noise "
          "0.0012 + 0.0019 (z - 0.4)^2 m", {0, 100, true});
  v.field("mask_gate_edge_sigmas", mg.edge_sigmas,
          "frames keep their depth within mask_gate_radius_px of a hole or of a bend of 1/z of more than this many sigma "
          "(second difference, in depth units, on the filtered depth)",
          {0, 100, true});
  v.field("mask_gate_simd", mg.simd, "SIMD inverse depth and edge seeds of the frames' depth edges (false: the scalar reference)");
  v.field("min_observations", c.semantics.min_observations, "instances detected in fewer frames are left out of the outputs (false positives)", {1, 1e6});
  auto& b = c.semantics.refinement;
  v.field("refine", b.enabled, "boundary refinement on (--no-refine turns it off)");
  v.field("refine_p_low", b.p_low, "boundary candidates have refine_p_low < p_o < refine_p_high", {0, 1});
  v.field("refine_p_high", b.p_high, "see refine_p_low", {0, 1});
  v.field("refine_pixel_threshold", b.pixel_threshold, "theta grows only when the surfel's pixel has p_o above this ...", {0, 1});
  v.field("refine_neighbourhood_px", b.neighbourhood_px, "... and an object pixel lies within this many pixels", {1, 32});
  v.field("refine_window", b.window, "n: frames per decision (1..254)", {1, 254});
  v.field("refine_sigma", b.sigma, "sigma_object: theta needed at the end of the window to assign the surfel", {0, 254});
  v.field("refine_assign_radius_px", b.assign_radius_px, "search radius (pixels) for the closest instance at assignment", {0, 64});
  auto& il = c.semantics.islands;
  v.field("islands", il.enabled,
          "drop the labels of an instance's small connected pieces (stray surfels a bleeding mask labelled)");
  v.field("islands_interval", il.interval, "frames between label-island passes (and one before the outputs)", {1, 1000});
  v.field("islands_link_factor", il.link_factor,
          "stable object surfels are connected when their centres are at most this times the sum of their radii apart",
          {0.5, 4});
  v.field("islands_min_fraction", il.min_fraction,
          "a piece with fewer surfels than this times its instance's largest piece is an island", {0, 1});

  v.section("relocalisation");
  auto& rl = c.relocalisation;
  v.field("enabled", rl.enabled, "after a lost frame, find the camera again from keyframes (ferns, ORB + PnP, then tracking); "
          "false: keep tracking from the constant-velocity guess");
  v.field("ferns", rl.ferns.ferns, "randomized ferns per keyframe code (Glocker et al.)", {1, 100000});
  v.field("fern_width", rl.ferns.width, "width of the downsampled image the ferns test", {4, 640});
  v.field("fern_height", rl.ferns.height, "height of the downsampled image the ferns test", {3, 480});
  v.field("fern_min_depth", rl.ferns.min_depth, "metres; lowest depth threshold of a fern", {0, 20});
  v.field("fern_max_depth", rl.ferns.max_depth, "metres; highest depth threshold of a fern", {0, 50, true});
  v.field("fern_seed", rl.ferns.seed, "seed of the fern positions and thresholds", {0, 1e9});
  v.field("new_keyframe_dissimilarity", rl.new_keyframe_dissimilarity,
          "a tracked frame becomes a keyframe when its fern code differs this much from every keyframe's", {0, 1});
  v.field("candidates", rl.candidates, "nearest keyframes (by fern code) whose features are matched for a lost frame", {1, 100});
  v.field("max_registrations", rl.max_registrations,
          "initial poses one feature search gives a lost camera (PnP poses with the most inliers, then the last tracked pose)", {1, 100});
  v.field("registrations_per_frame", rl.registrations_per_frame,
          "of them, registrations to the map (render + track) per lost frame; the rest on the next lost frames", {1, 100});
  v.field("max_features", rl.max_features, "ORB features per keyframe and per lost frame", {50, 10000});
  v.field("match_ratio", rl.match_ratio, "ratio test of feature matches (best / second best distance)", {0, 1, true});
  v.field("min_pnp_inliers", rl.min_pnp_inliers, "matches that must agree with a PnP pose for it to be tried", {6, 10000});
  v.field("pnp_reprojection_px", rl.pnp_reprojection_px, "PnP RANSAC inlier threshold (pixels)", {0, 100, true});
  v.field("history", rl.history, "acceptance: tracked frames whose medians (ICP residual, share of ICP pairs, share behind the model, photometric "
          "residual) are the reference", {3, 10000});
  v.field("max_rmse_ratio", rl.max_rmse_ratio, "acceptance of a registration: largest ICP RMSE over the reference's", {1, 100});
  v.field("lost_rmse_ratio", rl.lost_rmse_ratio,
          "a tracked frame whose ICP RMSE exceeds this times the reference's (or with too many points behind the model), "
          "with too few pairs or too large a photometric residual, is lost", {1, 100});
  v.field("max_rgb_ratio", rl.max_rgb_ratio,
          "acceptance: largest photometric RMSE over the reference's (see lost_rmse_ratio for tracked frames)",
          {1, 100});
  v.field("max_behind_ratio", rl.max_behind_ratio,
          "a tracked frame with a share of live points behind the model above this times the reference's (and above "
          "min_behind_model) disagrees in its geometry (see lost_rmse_ratio)", {1, 100});
  v.field("min_behind_model", rl.min_behind_model,
          "a tracked frame's share of live points behind the model up to this always passes", {0, 1});
  v.field("min_inlier_ratio", rl.min_inlier_ratio,
          "smallest share of ICP pairs over the reference's for a tracked frame (see lost_rmse_ratio)",
          {0, 1});
  v.field("min_registration_inlier_ratio", rl.min_registration_inlier_ratio,
          "acceptance of a registration: smallest share of ICP pairs over the reference's (lower than for tracked frames: "
          "after a gap the view holds surfaces the map does not have)", {0, 1});
  v.field("max_icp_rmse", rl.max_icp_rmse, "acceptance: largest point-to-plane RMSE (metres) of a registration, whatever the reference",
          {0, 1, true});
  v.field("max_time_gap", rl.max_time_gap,
          "a frame whose timestamp follows the previous one's by more than this times the usual interval comes after "
          "missing frames and is relocalised, not tracked from the guess (0 = off)", {0, 1e6});

  v.section("loop_closure");
  auto& lc = c.loop_closure;
  v.field("enabled", lc.enabled, "close local and global loops on a deformation graph (ElasticFusion); false = --no-loop-closure");
  v.field("local_interval", lc.local_interval, "tracked frames between local loop attempts (render the inactive map, register to it)", {1, 100000});
  v.field("global", lc.global, "also close global loops: fern matches with keyframes older than the active window");
  v.field("global_dissimilarity", lc.global_dissimilarity, "largest fern dissimilarity of a keyframe that is a global loop candidate", {0, 1});
  v.field("global_interval", lc.global_interval, "tracked frames between global loop attempts", {1, 100000});
  v.field("min_inactive_coverage", lc.min_inactive_coverage, "share of the image the inactive map must cover for a loop to be tried", {0, 1});
  v.field("min_correction", lc.min_correction,
          "metres: a correction that moves the frame's points less (RMS), or less than the registration's ICP residual, needs no closure", {0, 1});
  v.field("max_correction", lc.max_correction, "metres: a local loop that moves the camera more is refused", {0, 10, true});
  v.field("max_correction_deg", lc.max_correction_deg, "degrees: a local loop that turns the camera more is refused", {0, 180, true});
  v.field("max_rmse_ratio", lc.max_rmse_ratio, "acceptance: largest ICP RMSE of the loop registration over the recent tracked frames'", {1, 100});
  v.field("min_overlap_inliers", lc.min_overlap_inliers, "acceptance: ICP pairs as a share of the pixels the inactive map covers", {0, 1});
  v.field("occlusion_margin", lc.occlusion_margin, "metres: inactive surfaces farther than this behind the measured depth are hidden from the loop registration", {0, 10, true});
  v.field("min_explained_motion", lc.min_explained_motion,
          "acceptance: the drop of the mean squared ICP residual over the mean squared displacement of the frame's points "
          "(about 1/3 for a motion the surfaces pin down, 0 for a slide along a plane)", {0, 1});
  v.field("min_residual_improvement", lc.min_residual_improvement,
          "acceptance: share by which the registration must lower the ICP RMSE against the inactive map (from its value at the tracked pose)",
          {0, 1, false, true});
  v.field("min_constraint_share", lc.min_constraint_share,
          "acceptance: the weakest direction's share of the translation information (0 for a single plane, 1/3 at best)", {0, 1});
  v.field("constraint_stride", lc.constraint_stride, "pixels between the sampled loop constraints and pins (each way)", {1, 640});
  v.field("pin_weight", lc.pin_weight, "weight of the pins holding the inactive surfaces, relative to the loop constraints", {0, 1e6, true});
  v.field("max_mean_error_after", lc.max_mean_error_after,
          "metres: a closure whose constraints stay farther apart on average after optimisation is rejected", {0, 1, true});
  v.field("merge_distance", lc.merge_distance, "after a closure, an inactive surfel absorbs an active one closer than this times its radius", {0, 10});
  v.field("merge_normal_deg", lc.merge_normal_deg, "... whose normal is within this angle (degrees)", {0, 180});
  v.field("defer_apply", lc.defer_apply,
          "spread an accepted closure over the following frames: registration, then the optimisation and its check, then "
          "the active surfels and the poses, then the inactive surfels (apply_chunk_slots per frame) and the merging; "
          "false: all in the frame of the attempt");
  v.field("apply_chunk_slots", lc.apply_chunk_slots,
          "with defer_apply: map slots the second pass deforms per frame, continuing in the following frames, the merging "
          "with the last part (0: the whole second pass in one frame)", {0, 1e9});
  v.field("solve_iterations_per_frame", lc.solve_iterations_per_frame,
          "with defer_apply: Levenberg-Marquardt iterations of the graph's optimisation per frame (of graph_iterations), "
          "continuing at the end of the following frames (0: the whole optimisation in one frame)", {0, 1000});
  v.field("graph_surfels_per_node", lc.graph.surfels_per_node, "deformation graph: one node per this many surfels", {1, 1e7});
  v.field("graph_max_nodes", lc.graph.max_nodes, "deformation graph: most nodes", {2, 100000});
  v.field("graph_neighbours", lc.graph.neighbours, "deformation graph: k, the nodes moving a point and each node's neighbours", {1, 8});
  v.field("graph_temporal_candidates", lc.graph.temporal_candidates,
          "deformation graph: nodes nearest in time among which a point's k nearest in space are chosen", {2, 10000});
  v.field("graph_w_rot", lc.graph.w_rot, "deformation graph: weight of E_rot", {0, 1e6, true});
  v.field("graph_w_reg", lc.graph.w_reg, "deformation graph: weight of E_reg", {0, 1e6, true});
  v.field("graph_w_con", lc.graph.w_con, "deformation graph: weight of E_con", {0, 1e6, true});
  v.field("graph_iterations", lc.graph.iterations, "deformation graph: Levenberg-Marquardt iterations", {1, 1000});
}

struct Writer : Visitor {
  json::Value doc = json::Value(json::Object{});
  void section(const char* n) override { doc.set(n, json::Value(json::Object{})); }
  json::Value& sec() { return doc.asObject().back().second; }  // the section just opened
  void field(const char* n, double& v, const char*, Range) override { sec().set(n, v); }
  void field(const char* n, int& v, const char*, Range) override { sec().set(n, v); }
  void field(const char* n, bool& v, const char*) override { sec().set(n, v); }
  void field(const char* n, std::size_t& v, const char*, Range) override { sec().set(n, v); }
  using Visitor::field;
};

struct Reader : Visitor {
  const json::Value& doc;
  std::string source, cur;
  const json::Value* sec = nullptr;
  std::vector<std::string> seen;
  Reader(const json::Value& d, std::string s) : doc(d), source(std::move(s)) {}
  void section(const char* n) override {
    cur = n;
    sec = doc.find(cur);
    if (sec && !sec->isObject()) throw InputError(source + ": '" + cur + "' must be an object");
  }
  const json::Value* get(const char* n) {
    if (!sec) return nullptr;
    seen.push_back(cur + "." + n);
    return sec->find(n);
  }
  [[noreturn]] void bad(const char* n, const char* what) {
    throw InputError(source + ": " + cur + "." + n + " must be " + what);
  }
  void field(const char* n, double& v, const char*, Range) override {
    if (const auto* x = get(n)) {
      if (!x->isNumber()) bad(n, "a number");
      v = x->asNumber();
    }
  }
  void field(const char* n, int& v, const char*, Range) override {
    if (const auto* x = get(n)) {
      if (!x->isNumber() || !(std::abs(x->asNumber()) < 2e9) ||
          x->asNumber() != static_cast<double>(static_cast<int>(x->asNumber())))
        bad(n, "an integer");
      v = static_cast<int>(x->asNumber());
    }
  }
  void field(const char* n, bool& v, const char*) override {
    if (const auto* x = get(n)) {
      if (!x->isBool()) bad(n, "true or false");
      v = x->asBool();
    }
  }
  void field(const char* n, std::size_t& v, const char*, Range) override {
    if (const auto* x = get(n)) {
      if (!x->isNumber() || !(x->asNumber() >= 0 && x->asNumber() < 9e15) ||
          x->asNumber() != static_cast<double>(static_cast<long long>(x->asNumber())))
        bad(n, "a non-negative integer");
      v = static_cast<std::size_t>(x->asNumber());
    }
  }
  using Visitor::field;
};

/// Checks every numeric value against its range (whatever set it).
struct Checker : Visitor {
  std::string source, cur;
  explicit Checker(std::string s) : source(std::move(s)) {}
  void section(const char* n) override { cur = n; }
  void check(const char* n, double x, Range r) const {
    if (r.contains(x)) return;
    std::ostringstream v;
    v << x;
    throw InputError(source + ": " + cur + "." + n + " is " + v.str() + "; it must be in " + r.text());
  }
  void field(const char* n, double& v, const char*, Range r) override { check(n, v, r); }
  void field(const char* n, int& v, const char*, Range r) override { check(n, v, r); }
  void field(const char*, bool&, const char*) override {}
  void field(const char* n, std::size_t& v, const char*, Range r) override { check(n, static_cast<double>(v), r); }
  using Visitor::field;
};

struct Describer : Visitor {
  std::ostringstream out;
  std::string cur;
  void section(const char* n) override { cur = n; }
  template <typename T>
  void row(const char* n, const T& v, const std::string& range, const char* help) {
    std::ostringstream key, val;
    key << cur << '.' << n;
    val << v;
    out << std::left << std::setw(38) << key.str() << ' ' << std::setw(10) << val.str() << ' ' << std::setw(14) << range
        << ' ' << help << '\n';
  }
  void field(const char* n, double& v, const char* h, Range r) override { row(n, v, r.text(), h); }
  void field(const char* n, int& v, const char* h, Range r) override { row(n, v, r.text(), h); }
  void field(const char* n, bool& v, const char* h) override { row(n, v ? "true" : "false", "true|false", h); }
  void field(const char* n, std::size_t& v, const char* h, Range r) override { row(n, v, r.text(), h); }
  using Visitor::field;
};

}  // namespace

json::Value configToJson(const MapperConfig& config) {
  MapperConfig c = config;
  Writer w;
  visitAll(w, c);
  return w.doc;
}

void applyConfigJson(MapperConfig& config, const json::Value& doc, const std::string& source) {
  if (!doc.isObject()) throw InputError(source + ": the configuration must be a JSON object");
  Reader r(doc, source);
  visitAll(r, config);
  // Unknown keys are mistakes (typos would otherwise be ignored silently).
  const json::Value known = configToJson(config);
  for (const auto& [sec, fields] : doc.asObject()) {
    const json::Value* ks = known.find(sec);
    if (!ks) throw InputError(source + ": unknown section '" + sec + "'");
    if (!fields.isObject()) throw InputError(source + ": '" + sec + "' must be an object");
    for (const auto& [name, value] : fields.asObject()) {
      if (!ks->find(name)) throw InputError(source + ": unknown parameter '" + sec + "." + name + "'");
    }
  }
  validateConfig(config, source);
}

void validateConfig(const MapperConfig& config, const std::string& source) {
  MapperConfig c = config;
  Checker check(source);
  visitAll(check, c);
  auto need = [&](bool ok, const std::string& what) {
    if (!ok) throw InputError(source + ": " + what);
  };
  need(c.preprocess.min_depth < c.preprocess.max_depth, "preprocess.min_depth must be less than preprocess.max_depth");
  need(c.relocalisation.ferns.min_depth < c.relocalisation.ferns.max_depth,
       "relocalisation.fern_min_depth must be less than relocalisation.fern_max_depth");
  need(c.render.near < c.render.far, "render.near must be less than render.far");
  need(c.pipeline.colour_check.unregistered_below < c.pipeline.colour_check.registered_above,
       "pipeline.colour_unregistered_below must be less than pipeline.colour_registered_above");
  need(c.semantics.refinement.p_low < c.semantics.refinement.p_high,
       "semantics.refine_p_low must be less than semantics.refine_p_high");
  const auto& it = c.tracker.iterations;
  need(it[0] + it[1] + it[2] > 0, "tracker.iterations_level0..2 are all 0: no level would be tracked");
}

void loadConfigFile(MapperConfig& config, const std::filesystem::path& file) {
  applyConfigJson(config, json::parseFile(file), file.string());
}

std::string describeConfig(const MapperConfig& config) {
  MapperConfig c = config;
  Describer d;
  visitAll(d, c);
  return d.out.str();
}

}  // namespace instamap::pipeline
