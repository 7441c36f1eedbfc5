# The Python package `gpcomp` (pybind11 from Debian: pybind11-dev, python3-pybind11). The build
# lays out an importable package in <build>/python/gpcomp (the pure-Python files beside the
# compiled _core module) and a pyproject.toml there, so that
#   python3 -m pip install --no-build-isolation <build>/python
# installs it into the active virtual environment (or, with --user, the user's site-packages).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  # Debian's pybind11 and numpy belong to Debian's interpreter; prefer it to one earlier on PATH
  # (pyenv, conda) that has neither. Pass -DPython3_EXECUTABLE=... to choose another.
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_FOUND)
  find_package(pybind11 2.10 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "gpcomp: pybind11 or the Python development files not found: the Python package is not built "
                 "(tools/install-deps.sh installs them)")
  return()
endif()
message(STATUS "gpcomp: Python package for ${Python3_EXECUTABLE} (${Python3_VERSION}), pybind11 ${pybind11_VERSION}")

set(package_dir ${PROJECT_BINARY_DIR}/python/gpcomp)
pybind11_add_module(gpcomp_python NO_EXTRAS
  src/module.cpp
  src/model_binding.cpp
  src/fit_binding.cpp
  src/metrics_binding.cpp
  src/residuals_binding.cpp
  src/local_binding.cpp)
set_target_properties(gpcomp_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${package_dir})
target_include_directories(gpcomp_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The order of gp-fit's link line (tools/common/CMakeLists.txt says why it matters): the same
# copies of Eigen's inline kernels, so that a fit from Python is bit for bit gp-fit's.
target_link_libraries(gpcomp_python PRIVATE gpcomp_options gpcomp_train gpcomp_dynamics)
target_compile_options(gpcomp_python PRIVATE ${GPCOMP_WARNINGS})

# The pure-Python files, copied beside the module whenever they change.
file(GLOB python_files CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     gpcomp/*.py gpcomp/*.pyi gpcomp/py.typed pyproject.toml setup.py)
set(copied)
foreach(file ${python_files})
  add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/python/${file}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${file} ${PROJECT_BINARY_DIR}/python/${file}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${file})
  list(APPEND copied ${PROJECT_BINARY_DIR}/python/${file})
endforeach()
add_custom_target(gpcomp_python_files ALL DEPENDS ${copied})
add_dependencies(gpcomp_python gpcomp_python_files)

if(GPCOMP_BUILD_TESTS)
  # One ctest entry per test file, so that they run beside the C++ tests.
  file(GLOB python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(test ${python_tests})
    get_filename_component(name ${test} NAME_WE)
    add_test(NAME python.${name}
      COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test}
      WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    set_tests_properties(python.${name} PROPERTIES LABELS python
      ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${PROJECT_BINARY_DIR}/python;GPCOMP_BINARY_DIR=${PROJECT_BINARY_DIR};GPCOMP_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endforeach()
  # The documented install: pip into a fresh virtual environment, then import from outside the
  # build tree.
  add_test(NAME python.install
    COMMAND ${CMAKE_COMMAND} -E env GPCOMP_PYTHON=${Python3_EXECUTABLE}
            bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/install_check.sh ${PROJECT_BINARY_DIR}/python ${PROJECT_BINARY_DIR}/python-venv)
  set_tests_properties(python.install PROPERTIES LABELS python)
  # The example of tools/examples: fit in Python, save, reload through the C++ runtime (ctypes).
  add_test(NAME python.example
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/examples/python_fit_predict.py
            --runtime $<TARGET_FILE:gpcomp_runtime_shared> --out ${PROJECT_BINARY_DIR}/python-example)
  set_tests_properties(python.example PROPERTIES LABELS python ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${PROJECT_BINARY_DIR}/python")
endif()
