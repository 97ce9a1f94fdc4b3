# Install rules and the exported CMake package: find_package(instamap) gives
# the imported target instamap::instamap.
include(CMakePackageConfigHelpers)
set(INSTAMAP_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/instamap")

install(DIRECTORY "${PROJECT_SOURCE_DIR}/include/instamap"
        DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
install(TARGETS instamap EXPORT instamapTargets
        LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}"
        ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}"
        RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}"
        INCLUDES DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
install(TARGETS instamap_cli RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
install(FILES "${PROJECT_SOURCE_DIR}/models/rgb_weight.json" DESTINATION "${CMAKE_INSTALL_DATADIR}/instamap/models")
install(EXPORT instamapTargets NAMESPACE instamap:: DESTINATION "${INSTAMAP_CMAKE_DIR}")

configure_package_config_file("${PROJECT_SOURCE_DIR}/cmake/instamapConfig.cmake.in"
  "${PROJECT_BINARY_DIR}/instamapConfig.cmake" INSTALL_DESTINATION "${INSTAMAP_CMAKE_DIR}")
write_basic_package_version_file("${PROJECT_BINARY_DIR}/instamapConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/instamapConfig.cmake"
              "${PROJECT_BINARY_DIR}/instamapConfigVersion.cmake"
        DESTINATION "${INSTAMAP_CMAKE_DIR}")
install(FILES "${PROJECT_SOURCE_DIR}/LICENSE" DESTINATION "${CMAKE_INSTALL_DATADIR}/doc/instamap")
