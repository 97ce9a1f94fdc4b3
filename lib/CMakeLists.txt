# The viewer page's files, compiled in: its own template, style and script, and
# three.js r111 with its OrbitControls from Debian's libjs-three (docs/viewer.md).
find_path(INSTAMAP_THREE_DIR three.min.js PATHS /usr/share/javascript/three NO_DEFAULT_PATH)
if(NOT INSTAMAP_THREE_DIR OR NOT EXISTS "${INSTAMAP_THREE_DIR}/examples/js/controls/OrbitControls.js")
  message(FATAL_ERROR "three.js not found in /usr/share/javascript/three: install libjs-three (scripts/install-deps.sh)")
endif()
set(_assets_dir ${CMAKE_CURRENT_SOURCE_DIR}/report/assets)
set(_asset_names view.html view.css view.js three.min.js OrbitControls.js)
set(_asset_files ${_assets_dir}/view.html ${_assets_dir}/view.css ${_assets_dir}/view.js
    ${INSTAMAP_THREE_DIR}/three.min.js ${INSTAMAP_THREE_DIR}/examples/js/controls/OrbitControls.js)
# Lists cross the command line joined by "|".
string(REPLACE ";" "|" _asset_names_arg "${_asset_names}")
string(REPLACE ";" "|" _asset_files_arg "${_asset_files}")
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/view_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/view_assets.cpp "-DNAMES=${_asset_names_arg}"
          "-DFILES=${_asset_files_arg}" -P ${PROJECT_SOURCE_DIR}/cmake/EmbedAssets.cmake
  DEPENDS ${_asset_files} ${PROJECT_SOURCE_DIR}/cmake/EmbedAssets.cmake
  COMMENT "Embedding the viewer page's assets" VERBATIM)
add_library(instamap
  core/camera.cpp
  util/json.cpp
  util/atomic_file.cpp
  util/input_file.cpp
  io/run_folder.cpp
  io/image_file.cpp
  io/tum_list.cpp
  io/camera_config.cpp
  io/sequence.cpp
  io/trajectory_io.cpp
  io/predictions.cpp
  io/ply.cpp
  io/ply_header.cpp
  eval/trajectory_metrics.cpp
  eval/trajectory_plot.cpp
  eval/segmentation_iou.cpp
  eval/reconstruction_error.cpp
  eval/eval_json.cpp
  eval/trajectory_files.cpp
  synth/scene.cpp
  synth/camera_path.cpp
  synth/sensor_noise.cpp
  synth/renderer.cpp
  synth/detector_sim.cpp
  synth/sequence_writer.cpp
  synth/photometric_stretches.cpp
  preprocess/frame_preprocessor.cpp
  map/surfel_map.cpp
  map/splat_renderer.cpp
  map/surfel_fusion.cpp
  tracking/joint_tracker.cpp
  tracking/colour_registration.cpp
  tracking/rgb_weight.cpp
  tracking/rgb_features.cpp
  tracking/motion_model.cpp
  tracking/free_space.cpp
  learn/logistic_regression.cpp
  pipeline/config.cpp
  pipeline/mapper.cpp
  pipeline/weight_labelling.cpp
  pipeline/run_report.cpp
  pipeline/run_output.cpp
  io/surfel_ply.cpp
  io/ycb_video.cpp
  semantics/segmenter.cpp
  semantics/instance_association.cpp
  semantics/instance_table.cpp
  semantics/instance_fusion.cpp
  semantics/instance_extent.cpp
  semantics/geometric_outline.cpp
  semantics/boundary_refinement.cpp
  semantics/label_islands.cpp
  semantics/instance_export.cpp
  semantics/mask_depth_gate.cpp
  util/base64.cpp
  util/simd.cpp
  util/radix_sort.cpp
  tracking/gauss_newton_simd.cpp
  preprocess/bilateral_simd.cpp
  preprocess/pyramid_simd.cpp
  map/fusion_association_simd.cpp
  map/splat_simd.cpp
  map/point_projection_simd.cpp
  loop/node_binding_simd.cpp
  semantics/semantic_simd.cpp
  report/map_views.cpp
  report/view_page.cpp
  loop/fern_database.cpp
  loop/relocaliser.cpp
  loop/time_gap.cpp
  loop/deformation_graph.cpp
  loop/loop_closure.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/view_assets.cpp
)
add_library(instamap::instamap ALIAS instamap)
# Highway's foreach_target re-includes each SIMD source by its path under lib/.
target_include_directories(instamap PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(instamap PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(instamap
  PUBLIC Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs
  PRIVATE opencv_features2d opencv_calib3d  # relocalisation: ORB features, PnP RANSAC
          Ceres::ceres  # the deformation graph of loop closure (sparse normal Cholesky)
          hwy::hwy  # Highway: SIMD kernels with runtime dispatch (util/simd.hpp)
          OpenMP::OpenMP_CXX Threads::Threads $<BUILD_INTERFACE:instamap_strict_options>
          # PCL (kd-tree, ICP) is private: only the reconstruction evaluation uses it.
          pcl_common pcl_kdtree pcl_registration
          # matio reads YCB-Video's meta.mat.
          PkgConfig::MATIO ZLIB::ZLIB)
# GCC 12 reports false -Warray-bounds in Eigen's SSE loads of 3-vectors inside
# PCL's ICP templates (Umeyama); only this file instantiates them.
# The shipped weight model's fallback location (uninstalled builds).
set_source_files_properties(tracking/rgb_weight.cpp PROPERTIES COMPILE_DEFINITIONS INSTAMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/view_assets.cpp PROPERTIES INCLUDE_DIRECTORIES ${CMAKE_CURRENT_SOURCE_DIR}/report)
set_source_files_properties(eval/reconstruction_error.cpp PROPERTIES COMPILE_OPTIONS "-Wno-array-bounds")
# The SIMD splat, point projection, association, pyramid maps, node search and depth-edge seeds compute exactly what their scalar
# references compute, operation by operation; without contraction of a
# multiply and an add into one FMA (which the AVX2/AVX-512 variants and
# -march=native builds would otherwise do), both give the same bits on every
# CPU, and the tests compare them exactly.
set_source_files_properties(map/splat_simd.cpp map/point_projection_simd.cpp map/fusion_association_simd.cpp map/splat_renderer.cpp
                            map/surfel_fusion.cpp preprocess/pyramid_simd.cpp preprocess/frame_preprocessor.cpp
                            loop/node_binding_simd.cpp loop/deformation_graph.cpp
                            semantics/semantic_simd.cpp semantics/mask_depth_gate.cpp
                            PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
set_target_properties(instamap PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
# The fuzz targets (tests/fuzz) link only the parsers of outside input and
# what those call: 17 of the library's sources, so the fuzz build compiles
# those, not all (fuzz.sh builds the fuzz targets only). A parser that comes
# to call another source fails to link (an undefined reference): add the
# source here.
if(INSTAMAP_FUZZ)
  add_library(instamap_parsers STATIC
    core/camera.cpp util/json.cpp util/atomic_file.cpp util/input_file.cpp
    io/image_file.cpp io/tum_list.cpp io/camera_config.cpp io/sequence.cpp io/trajectory_io.cpp
    io/predictions.cpp io/ply.cpp io/ply_header.cpp io/surfel_ply.cpp io/ycb_video.cpp
    pipeline/config.cpp tracking/rgb_features.cpp tracking/rgb_weight.cpp)
  target_include_directories(instamap_parsers PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} PUBLIC ${PROJECT_SOURCE_DIR}/include)
  target_link_libraries(instamap_parsers
    PUBLIC Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs
    PRIVATE hwy::hwy OpenMP::OpenMP_CXX PkgConfig::MATIO ZLIB::ZLIB instamap_strict_options)
endif()
# Clang 14 crashes (X86 instruction selection in the AVX3 variant) compiling the
# Gauss-Newton rows with debug info and the fuzz build's sanitizers together;
# without debug info for this one file it compiles. The fuzz targets do not run it.
if(INSTAMAP_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 15)
  set_source_files_properties(tracking/gauss_newton_simd.cpp PROPERTIES COMPILE_OPTIONS "-g0")
endif()
# After every per-source option above (instamap_precompile skips those sources).
instamap_precompile(instamap)
if(INSTAMAP_FUZZ)
  instamap_precompile(instamap_parsers)
endif()
