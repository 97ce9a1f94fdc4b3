# libFuzzer targets, one per parser of outside input (docs/fuzzing.md).
# Built only in a clang configuration with -DINSTAMAP_FUZZ=ON (scripts/fuzz.sh),
# where the parsers (instamap_parsers, lib/CMakeLists.txt) are compiled with
# coverage instrumentation and AddressSanitizer + UndefinedBehaviorSanitizer.
set(INSTAMAP_FUZZ_TARGETS json config rgb_weight_model predictions ply tum camera ycb_meta CACHE INTERNAL "")
foreach(t ${INSTAMAP_FUZZ_TARGETS})
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE instamap_parsers instamap_build_options)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE PkgConfig::MATIO)
