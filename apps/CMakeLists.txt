add_executable(instamap_cli
  instamap/main.cpp
  instamap/args.cpp
  instamap/cmd_synth.cpp
  instamap/cmd_eval.cpp
  instamap/cmd_demo.cpp
  instamap/cmd_run.cpp
  instamap/cmd_train_weight.cpp
  instamap/cmd_view.cpp)
target_compile_definitions(instamap_cli PRIVATE INSTAMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(instamap_cli PROPERTIES OUTPUT_NAME instamap)
target_link_libraries(instamap_cli PRIVATE instamap::instamap OpenMP::OpenMP_CXX instamap_strict_options)
instamap_precompile(instamap_cli)
