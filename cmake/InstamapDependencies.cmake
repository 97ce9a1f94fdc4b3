# All third-party discovery lives here. Every package is a Debian 12 package
# (scripts/install-deps.sh installs them).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Threads REQUIRED)
find_package(PCL 1.10 REQUIRED COMPONENTS common io kdtree registration)
find_package(flann REQUIRED)
find_package(Ceres REQUIRED)
find_package(hwy REQUIRED)  # Google Highway: portable SIMD with runtime dispatch
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
find_package(ZLIB REQUIRED)  # inflating MAT v5 variable headers before matio reads them
if(INSTAMAP_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(INSTAMAP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
