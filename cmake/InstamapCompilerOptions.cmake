# Compiler options for instamap's own targets: applied through the interface
# target instamap_build_options, never leaked into the installed package.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# Precompiled headers (INSTAMAP_PCH): the standard, Eigen and OpenCV headers
# almost every translation unit parses, about 2.5 s of each compile. Only a
# build-time measure: every source still includes what it uses, and the
# package consumer test compiles the installed headers without them.
set(INSTAMAP_PCH_HEADERS <algorithm> <cmath> <cstdint> <filesystem> <fstream> <map> <sstream> <string> <vector>
    <Eigen/Core> <Eigen/Geometry> <opencv2/core.hpp> <opencv2/imgproc.hpp>)
# instamap_precompile(<target> [HEADERS...]): the common list plus the given
# headers. Call it after the target's per-source COMPILE_OPTIONS: a source with
# options of its own is compiled without the header, because GCC 12 uses the
# header's optimisation options for it instead (measured: the AVX2 variants
# contracted into FMAs again despite -ffp-contract=off, and the Python masks
# lost their vectorisation without -fno-trapping-math).
function(instamap_precompile target)
  if(NOT INSTAMAP_PCH)
    return()
  endif()
  target_precompile_headers(${target} PRIVATE ${INSTAMAP_PCH_HEADERS} ${ARGN})
  get_target_property(_sources ${target} SOURCES)
  foreach(_source ${_sources})
    get_source_file_property(_options ${_source} COMPILE_OPTIONS)
    if(_options)
      set_source_files_properties(${_source} PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
    endif()
  endforeach()
endfunction()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG" CACHE STRING "" FORCE)

add_library(instamap_build_options INTERFACE)
target_compile_options(instamap_build_options INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
  -Wcast-align -Woverloaded-virtual -Wnull-dereference)
# Library and apps only: accidental float->double promotion costs speed in
# per-pixel code; tests mix the two freely.
add_library(instamap_strict_options INTERFACE)
target_compile_options(instamap_strict_options INTERFACE -Wdouble-promotion)
target_link_libraries(instamap_strict_options INTERFACE instamap_build_options)
if(INSTAMAP_WERROR)
  target_compile_options(instamap_build_options INTERFACE -Werror)
endif()
if(INSTAMAP_NATIVE)
  target_compile_options(instamap_build_options INTERFACE -march=native)
endif()
if(INSTAMAP_SANITIZE)
  set(_san -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_compile_options(instamap_build_options INTERFACE ${_san})
  target_link_options(instamap_build_options INTERFACE ${_san})
endif()
if(INSTAMAP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "INSTAMAP_FUZZ needs clang (libFuzzer): configure with CXX=clang++ CC=clang")
  endif()
  set(_fuzz -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  target_compile_options(instamap_build_options INTERFACE ${_fuzz})
  target_link_options(instamap_build_options INTERFACE -fsanitize=address,undefined)
endif()
