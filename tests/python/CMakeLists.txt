# pytest suites of the Python API, driven from ctest with Debian's python3.
# The package comes from the build tree (PYTHONPATH); under ASan the
# sanitizer runtime is preloaded into python3, which is not instrumented.
set(env "PYTHONPATH=${INSTAMAP_PYTHON_BUILD_DIR}" "INSTAMAP_CLI=$<TARGET_FILE:instamap_cli>" "PYTHONDONTWRITEBYTECODE=1")
if(INSTAMAP_SANITIZE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE asan_rt OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so.6 OUTPUT_VARIABLE cxx_rt OUTPUT_STRIP_TRAILING_WHITESPACE)
  # libstdc++ right after the runtime: python3 does not link it, and ASan's
  # __cxa_throw interceptor must find it at start-up or the first C++ throw aborts.
  # The interpreter's own allocations are not freed at exit: leak checks stay off here.
  list(APPEND env "LD_PRELOAD=${asan_rt} ${cxx_rt}" "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
endif()
set(pytest ${INSTAMAP_PYTHON} -m pytest -q -p no:cacheprovider)
add_test(NAME python.api
         COMMAND ${pytest} --basetemp=${CMAKE_CURRENT_BINARY_DIR}/api ${CMAKE_CURRENT_SOURCE_DIR}/test_mapping.py
                 ${CMAKE_CURRENT_SOURCE_DIR}/test_arrays.py ${CMAKE_CURRENT_SOURCE_DIR}/test_threads.py)
set_tests_properties(python.api PROPERTIES LABELS "unit;python" TIMEOUT 900 ENVIRONMENT "${env}")
if(NOT INSTAMAP_SANITIZE)  # torch under a preloaded ASan runtime is out of scope
  add_test(NAME python.export_maskrcnn_map
           COMMAND ${pytest} --basetemp=${CMAKE_CURRENT_BINARY_DIR}/exporter ${CMAKE_CURRENT_SOURCE_DIR}/test_exporter.py)
  set_tests_properties(python.export_maskrcnn_map PROPERTIES LABELS "unit;python" TIMEOUT 600 ENVIRONMENT "${env}")
endif()
