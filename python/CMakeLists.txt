# The Python module `instamap`: a pure-Python package (python/instamap) over
# the pybind11 extension _instamap, linked against the same shared library.
# Built by default when pybind11 (Debian: python3-pybind11) is present.
set(PYBIND11_FINDPYTHON ON)
# Debian's python3 (where apt puts numpy and pytest), not whichever is first in PATH.
find_program(INSTAMAP_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(INSTAMAP_PYTHON AND NOT Python3_EXECUTABLE)
  set(Python3_EXECUTABLE ${INSTAMAP_PYTHON})
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND OR NOT Python3_FOUND)
  message(STATUS "instamap: pybind11 or Python 3 development files not found; the Python module is not built "
                 "(Debian: apt-get install python3-pybind11 python3-dev)")
  set(INSTAMAP_PYTHON_BUILT OFF PARENT_SCOPE)
  return()
endif()
set(INSTAMAP_PYTHON_BUILT ON PARENT_SCOPE)

# The package in the build tree: build/<cfg>/python/instamap (PYTHONPATH=build/<cfg>/python).
set(pkg_dir ${CMAKE_CURRENT_BINARY_DIR}/instamap)
set(INSTAMAP_PYTHON_BUILD_DIR ${CMAKE_CURRENT_BINARY_DIR} PARENT_SCOPE)
# NO_EXTRAS: no LTO (slow to link, nothing to gain across this thin layer).
pybind11_add_module(_instamap MODULE NO_EXTRAS src/module.cpp src/sequence.cpp src/mapper.cpp src/masks.cpp src/eval.cpp)
target_link_libraries(_instamap PRIVATE instamap::instamap OpenMP::OpenMP_CXX instamap_build_options)
# The mask conversion's selects vectorise only when float compares may not trap
# (no change to any result: nothing here reads floating-point exception flags).
set_source_files_properties(src/masks.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
instamap_precompile(_instamap <pybind11/pybind11.h> <pybind11/numpy.h> <pybind11/stl.h>)
set_target_properties(_instamap PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${pkg_dir})
set(py_sources instamap/__init__.py instamap/eval.py)
foreach(f ${py_sources})
  configure_file(${f} ${CMAKE_CURRENT_BINARY_DIR}/${f} COPYONLY)
endforeach()

# Installed next to Debian's Python: <prefix>/lib/python3/dist-packages for
# prefix /usr (where apt's python3 looks), else <prefix>/lib/python3.X/dist-packages
# (on Debian's sys.path for /usr/local); anything else needs PYTHONPATH.
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(_py_default "lib/python3/dist-packages")
else()
  set(_py_default "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages")
endif()
set(INSTAMAP_PYTHON_INSTALL_DIR "${_py_default}" CACHE STRING "Where `cmake --install` puts the Python package (relative to the prefix)")
file(RELATIVE_PATH _rel "${CMAKE_INSTALL_PREFIX}/${INSTAMAP_PYTHON_INSTALL_DIR}/instamap" "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}")
set_target_properties(_instamap PROPERTIES INSTALL_RPATH "$ORIGIN/${_rel}")
install(TARGETS _instamap LIBRARY DESTINATION "${INSTAMAP_PYTHON_INSTALL_DIR}/instamap")
install(FILES ${py_sources} DESTINATION "${INSTAMAP_PYTHON_INSTALL_DIR}/instamap")
