cmake_minimum_required(VERSION 3.22)
# PCL's config pulls in VTK, whose MPI target needs the C language enabled.
project(instamap VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Instance-aware semantic 3D mapping from RGB-D video on the CPU")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(INSTAMAP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(INSTAMAP_BUILD_PYTHON "Build the Python module (needs pybind11; skipped with a message when absent)" ON)
option(INSTAMAP_BUILD_BENCH "Build the Google Benchmark programs in bench/" OFF)
option(INSTAMAP_NATIVE "Compile with -march=native (not for installed/distributed builds)" OFF)
option(INSTAMAP_WERROR "Treat compiler warnings as errors" OFF)
option(INSTAMAP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(INSTAMAP_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only; instruments the parsers)" OFF)
option(INSTAMAP_PCH "Precompile the common third-party headers (build time only; no effect on the code)" ON)
option(BUILD_SHARED_LIBS "Build instamap as a shared library" ON)
set(INSTAMAP_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with the real RGB-D sequences read by tests labelled 'realdata'")

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(InstamapCompilerOptions)
include(InstamapDependencies)

include(GNUInstallDirs)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

add_subdirectory(lib)
add_subdirectory(apps)
set(INSTAMAP_PYTHON_BUILT OFF)
if(INSTAMAP_BUILD_PYTHON AND NOT INSTAMAP_FUZZ)
  add_subdirectory(python)
endif()

if(INSTAMAP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(INSTAMAP_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(INSTAMAP_BUILD_BENCH)
  add_subdirectory(bench)
endif()

include(InstamapPackage)
