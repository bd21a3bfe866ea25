# The optional Python module (pybind11, NumPy): build/python/hlmpc*.so, importable with
# PYTHONPATH=build/python. Without pybind11 the build goes on without it.
# Debian's interpreter, which has python3-numpy and python3-pytest: the python3 on PATH may be
# another one without them.
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development QUIET)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND OR NOT Python3_FOUND)
  message(STATUS "pybind11 or Python 3 development files not found: the Python module is not "
                 "built (install pybind11-dev python3-pybind11 python3-numpy)")
  return()
endif()
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# NO_EXTRAS: no link-time optimisation, whose serial LTRANS jobs cost CI a minute.
pybind11_add_module(hlmpc_python MODULE NO_EXTRAS hlmpc_module.cpp)
set_target_properties(hlmpc_python PROPERTIES OUTPUT_NAME hlmpc
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
# The programs library: the solvers and hlmpc.solve's back ends, compiled once for the programs.
target_link_libraries(hlmpc_python PRIVATE hlmpc_programs_solve CLI11::CLI11 hlmpc_warnings)
# Installed where the prefix's Python finds it: <prefix>/lib/python3/dist-packages (Debian).
set(HLMPC_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "where cmake --install puts the Python module, relative to the prefix")
install(TARGETS hlmpc_python LIBRARY DESTINATION ${HLMPC_PYTHON_INSTALL_DIR})
set(HLMPC_HAVE_PYTHON_MODULE ON PARENT_SCOPE)
set(HLMPC_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)
