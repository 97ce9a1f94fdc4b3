add_executable(instamap_bench_kernels kernels.cpp)
target_link_libraries(instamap_bench_kernels PRIVATE instamap::instamap benchmark::benchmark OpenMP::OpenMP_CXX instamap_strict_options)
