include(GoogleTest)

# The sanitizer build compiles the tests themselves without optimisation (the
# library keeps its -O1): their own code does little work at run time, and
# -O0 compiles it faster.
if(INSTAMAP_SANITIZE)
  add_compile_options(-O0)
endif()

add_library(instamap_test_support STATIC support/test_support.cpp)
target_include_directories(instamap_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(instamap_test_support PUBLIC instamap::instamap GTest::gtest instamap_build_options)
target_compile_definitions(instamap_test_support PUBLIC INSTAMAP_DATA_DIR="${INSTAMAP_DATA_DIR}")

# instamap_test(<name> [NO_PCH] LABELS <labels...> SOURCES <files...>)
# The first test (test_util) precompiles the headers; the others reuse them
# (same flags), unless NO_PCH (a test with other flags, e.g. PCL's).
function(instamap_test name)
  cmake_parse_arguments(T "NO_PCH" "ENV" "SOURCES;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE instamap_test_support GTest::gtest_main OpenMP::OpenMP_CXX)
  if(name STREQUAL "test_util")
    instamap_precompile(${name} <gtest/gtest.h>)
  elseif(INSTAMAP_PCH AND NOT T_NO_PCH)
    target_precompile_headers(${name} REUSE_FROM test_util)
  endif()
  if(NOT T_ENV)
    set(T_ENV "INSTAMAP_TEST_ENV=none")
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS "${T_LABELS}" ENVIRONMENT "${T_ENV}")
endfunction()

instamap_test(test_util LABELS unit SOURCES util/json_test.cpp util/files_test.cpp util/radix_sort_test.cpp)
instamap_test(test_io LABELS unit SOURCES
  io/tum_list_test.cpp io/camera_config_test.cpp io/sequence_test.cpp
  io/trajectory_io_test.cpp io/predictions_test.cpp io/ply_test.cpp io/ycb_video_test.cpp io/run_folder_test.cpp)
instamap_test(test_eval LABELS unit SOURCES eval/trajectory_metrics_test.cpp eval/segmentation_iou_test.cpp
  eval/reconstruction_error_test.cpp)
instamap_test(test_synth LABELS unit SOURCES
  synth/scene_test.cpp synth/renderer_test.cpp synth/detector_sim_test.cpp synth/sequence_writer_test.cpp)
instamap_test(test_preprocess LABELS unit SOURCES preprocess/preprocess_test.cpp preprocess/bilateral_simd_test.cpp
  preprocess/pyramid_simd_test.cpp)
target_link_libraries(test_preprocess PRIVATE hwy::hwy)  # runs the SIMD kernels on every target
instamap_test(test_map LABELS unit SOURCES map/surfel_map_test.cpp map/splat_renderer_test.cpp map/surfel_fusion_test.cpp map/fusion_association_simd_test.cpp)
target_link_libraries(test_map PRIVATE hwy::hwy)  # runs the SIMD kernels on every target
instamap_test(test_tracking LABELS unit SOURCES tracking/residuals_test.cpp tracking/joint_tracker_test.cpp
  tracking/rgb_weight_test.cpp tracking/simd_kernels_test.cpp tracking/motion_model_test.cpp tracking/free_space_test.cpp tracking/colour_registration_test.cpp learn/logistic_regression_test.cpp)
target_link_libraries(test_tracking PRIVATE hwy::hwy)  # runs the SIMD kernels on every target
instamap_test(test_semantics LABELS unit SOURCES
  semantics/instance_association_test.cpp semantics/instance_table_test.cpp semantics/instance_extent_test.cpp semantics/geometric_outline_test.cpp semantics/instance_fusion_test.cpp
  semantics/boundary_refinement_test.cpp semantics/segmenter_test.cpp semantics/instance_export_test.cpp
  semantics/label_islands_test.cpp semantics/mask_depth_gate_test.cpp semantics/semantic_simd_test.cpp)
target_link_libraries(test_semantics PRIVATE hwy::hwy)  # runs the SIMD kernels on every target
instamap_test(test_pipeline LABELS unit SOURCES pipeline/mapper_test.cpp)
# The mapper's tests once more on the scalar reference kernels (INSTAMAP_SIMD=scalar, util/simd.hpp).
add_test(NAME simd.scalar_reference_mapper COMMAND test_pipeline)
set_tests_properties(simd.scalar_reference_mapper PROPERTIES ENVIRONMENT INSTAMAP_SIMD=scalar LABELS unit)
instamap_test(test_loop LABELS unit SOURCES loop/relocalisation_test.cpp)
instamap_test(test_loop_closure LABELS unit SOURCES loop/deformation_graph_test.cpp loop/loop_closure_test.cpp)
target_link_libraries(test_loop_closure PRIVATE Ceres::ceres)  # ceres::Jet for the derivative check
instamap_test(test_report LABELS unit SOURCES report/view_page_test.cpp report/map_views_test.cpp)
# The viewer page in headless Chromium (docs/viewer.md): label "browser".
find_program(INSTAMAP_CHROMIUM NAMES chromium chromium-browser)
if(NOT INSTAMAP_CHROMIUM)
  set(INSTAMAP_CHROMIUM "")
endif()
instamap_test(test_browser LABELS browser SOURCES report/browser_test.cpp)
target_compile_definitions(test_browser PRIVATE INSTAMAP_CLI="$<TARGET_FILE:instamap_cli>"
                           INSTAMAP_CHROMIUM="${INSTAMAP_CHROMIUM}")
# Interoperability with PCL (its headers compile slowly: one small binary).
instamap_test(test_pcl_interop NO_PCH LABELS unit SOURCES io/pcl_ply_test.cpp)
target_include_directories(test_pcl_interop SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(test_pcl_interop PRIVATE ${PCL_DEFINITIONS})
target_link_libraries(test_pcl_interop PRIVATE ${PCL_LIBRARIES})
# Tests on ../shared/data: they fail (not skip) when the folder is missing.
instamap_test(test_realdata LABELS realdata SOURCES eval/realdata_test.cpp)

add_subdirectory(cli)
if(INSTAMAP_PYTHON_BUILT)
  add_subdirectory(python)
elseif(INSTAMAP_BUILD_PYTHON)
  # The README's test command installs pybind11: a missing module is a failure, not a skip.
  add_test(NAME python.module_built COMMAND ${CMAKE_COMMAND} -E false)
  set_tests_properties(python.module_built PROPERTIES LABELS "unit;python")
endif()
add_subdirectory(consumer)
