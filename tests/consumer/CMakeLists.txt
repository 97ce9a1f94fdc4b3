# Installs instamap into a scratch prefix and builds a separate project that
# uses find_package(instamap) -- the "link into other robotics code" case.
set(prefix ${CMAKE_CURRENT_BINARY_DIR}/prefix)
set(cbuild ${CMAKE_CURRENT_BINARY_DIR}/consumer-build)
add_test(NAME package.install
         COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${prefix})
add_test(NAME package.consumer_configure
         COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/project -B ${cbuild}
                 -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release)
add_test(NAME package.consumer_build COMMAND ${CMAKE_COMMAND} --build ${cbuild})
add_test(NAME package.consumer_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${CMAKE_CURRENT_BINARY_DIR}/consumer-seq)
set_tests_properties(package.consumer_clean PROPERTIES FIXTURES_SETUP consumer_clean LABELS "package")
add_test(NAME package.consumer_run COMMAND ${cbuild}/consumer ${CMAKE_CURRENT_BINARY_DIR}/consumer-seq)
set_tests_properties(package.install PROPERTIES FIXTURES_SETUP pkg_installed LABELS "package")
set_tests_properties(package.consumer_configure PROPERTIES FIXTURES_REQUIRED pkg_installed FIXTURES_SETUP pkg_configured LABELS "package")
set_tests_properties(package.consumer_build PROPERTIES FIXTURES_REQUIRED pkg_configured FIXTURES_SETUP pkg_built LABELS "package")
set_tests_properties(package.consumer_run PROPERTIES FIXTURES_REQUIRED "pkg_built;consumer_clean" LABELS "package"
                     PASS_REGULAR_EXPRESSION "consumer ok: 8 frames, ATE 0\\.00[0-9]+ m")

# The installed Python module: found under the prefix (no build-tree path),
# its library found through the module's RPATH, the README example run on it.
if(INSTAMAP_PYTHON_BUILT)
  add_test(NAME package.python_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${CMAKE_CURRENT_BINARY_DIR}/py-seq)
  set_tests_properties(package.python_clean PROPERTIES FIXTURES_SETUP py_clean LABELS "package")
  add_test(NAME package.python_synth COMMAND ${prefix}/bin/instamap synth ${CMAKE_CURRENT_BINARY_DIR}/py-seq
           --frames 20 --width 160 --height 120)
  set_tests_properties(package.python_synth PROPERTIES FIXTURES_REQUIRED "pkg_installed;py_clean" FIXTURES_SETUP py_seq
                       LABELS "package")
  add_test(NAME package.python_example
           COMMAND ${INSTAMAP_PYTHON} ${PROJECT_SOURCE_DIR}/examples/python/map_sequence.py ${CMAKE_CURRENT_BINARY_DIR}/py-seq)
  set_tests_properties(package.python_example PROPERTIES FIXTURES_REQUIRED "pkg_installed;py_seq" LABELS "package"
                       ENVIRONMENT "PYTHONPATH=${prefix}/${INSTAMAP_PYTHON_INSTALL_DIR};PYTHONDONTWRITEBYTECODE=1"
                       PASS_REGULAR_EXPRESSION "20 frames, [0-9]+ surfels.*ATE RMSE 0\\.0[0-9]+ m \\(20 pairs\\).*instance [0-9]+: ")
endif()
