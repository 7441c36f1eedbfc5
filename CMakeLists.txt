cmake_minimum_required(VERSION 3.25)
project(gpcomp VERSION 0.1.0 LANGUAGES C CXX)

# gpcomp: Gaussian-process residual dynamics for robot control.
#   gpcomp::runtime  - model loading and prediction (Eigen + nlohmann-json only)
#   gpcomp::table    - the one table type (named columns) and its CSV reading and writing
#   gpcomp::train    - training: kernels' derivatives, marginal likelihood, optimisers (alias:
#                      gpcomp::gpcomp, its earlier name)
#   gpcomp::dynamics - nominal inverse dynamics from a URDF (KDL + urdfdom), log differentiation,
#                      residual data sets from robot logs (gp-residual, gp-sim --urdf)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 99)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)  # for clang-tidy (lint.function_size) and editors
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GPCOMP_BUILD_TESTS "Build the test suite" ON)
option(GPCOMP_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(GPCOMP_BUILD_TOOLS "Build the command-line tools" ON)
option(GPCOMP_NATIVE_ARCH "Compile for this machine's CPU (-march=native)" ON)
option(GPCOMP_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(GPCOMP_TSAN "Build with ThreadSanitizer (the test command runs the threaded tests so)" OFF)
option(GPCOMP_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang; with ASan + UBSan)" OFF)
option(GPCOMP_MPI "Build gp-fit to split sparse fits over MPI processes (mpirun; Open MPI)" OFF)
option(GPCOMP_PYTHON "Build the Python package (python/; pybind11): skipped when pybind11 is not found" ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(Ceres 2.1 REQUIRED)
find_package(NLopt 2.7 REQUIRED)
find_package(Threads REQUIRED)
set(BLA_VENDOR OpenBLAS)
find_package(BLAS REQUIRED)
find_package(LAPACK REQUIRED)
find_library(GPCOMP_LAPACKE_LIBRARY NAMES lapacke REQUIRED)
find_path(GPCOMP_LAPACKE_INCLUDE_DIR NAMES lapacke.h REQUIRED)
# Rigid-body dynamics (Debian: liborocos-kdl-dev, liburdfdom-dev). KDL's CMake config defines no
# imported target, only the library name: link it by path, as LAPACKE above.
find_package(orocos_kdl 1.4 CONFIG REQUIRED)
find_library(GPCOMP_KDL_LIBRARY NAMES orocos-kdl REQUIRED)
find_path(GPCOMP_KDL_INCLUDE_DIR NAMES kdl/chainidsolver_recursive_newton_euler.hpp REQUIRED)
find_package(urdfdom CONFIG REQUIRED)

set(GPCOMP_WARNINGS -Wall -Wextra -Wpedantic)
# Extra compile flags of the test programs and the tools, not of the libraries. The test command's
# sanitizer builds pass -O0: those files are mostly GoogleTest and CLI code, which compile twice
# as fast unoptimised, while the libraries they exercise keep -O1.
set(GPCOMP_PROGRAM_FLAGS "" CACHE STRING "Extra compile flags of the test programs and tools (e.g. -O0)")
separate_arguments(GPCOMP_PROGRAM_FLAGS_LIST UNIX_COMMAND "${GPCOMP_PROGRAM_FLAGS}")
set(GPCOMP_ARCH_FLAGS "")
if(GPCOMP_NATIVE_ARCH)
  # AVX-512 stays off: GCC 12 reports false -Wmaybe-uninitialized / -Warray-bounds inside its
  # AVX-512 intrinsics when Eigen's vector code is inlined (GCC bug 105593). AVX2 + FMA remain.
  set(GPCOMP_ARCH_FLAGS -march=native -mno-avx512f)
endif()
# Every translation unit that shares Eigen objects must agree on their alignment, or memory
# allocated with one setting is freed with another. Pin it in the runtime's public interface so
# that tests and consumers (whatever their -march) match the libraries.
set(GPCOMP_EIGEN_ABI EIGEN_MAX_ALIGN_BYTES=32)
add_compile_options(${GPCOMP_ARCH_FLAGS})
# The runtime's names from before it moved to gpcomp::runtime (gpcomp::Predictor, ...) stay for
# installed consumers; nothing in this project may use them. A directory property, so that it
# reaches every target here and none of the installed targets' interfaces (tests/consumer uses
# the old names).
add_compile_definitions(GPCOMP_NO_DEPRECATED_NAMES)
if((GPCOMP_SANITIZE OR GPCOMP_BUILD_FUZZERS) AND GPCOMP_TSAN)
  message(FATAL_ERROR "GPCOMP_TSAN cannot be combined with AddressSanitizer (GPCOMP_SANITIZE, GPCOMP_BUILD_FUZZERS)")
endif()
if(GPCOMP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(GPCOMP_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(GPCOMP_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "GPCOMP_BUILD_FUZZERS needs clang (libFuzzer): configure with CC=clang CXX=clang++")
  endif()
  # Every object gets libFuzzer's coverage instrumentation and the sanitizers; only the fuzz
  # targets link libFuzzer itself (its main), in fuzz/CMakeLists.txt.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---------------------------------------------------------------- runtime library
add_library(gpcomp_runtime
  src/runtime/atomic_file.cpp
  src/runtime/base64.cpp
  src/runtime/c_api.cpp
  src/runtime/error.cpp
  src/runtime/error_bound.cpp
  src/runtime/explicit_basis.cpp
  src/runtime/kernel.cpp
  src/runtime/kernel_row.cpp
  src/runtime/local_gp.cpp
  src/runtime/kernel_spec.cpp
  src/runtime/model.cpp
  src/runtime/model_io.cpp
  src/runtime/online_exchange.cpp
  src/runtime/online_gp.cpp
  src/runtime/predictor.cpp
  src/runtime/rigid_body_regressor.cpp
  src/runtime/sha256.cpp
  src/runtime/version.cpp
)
add_library(gpcomp::runtime ALIAS gpcomp_runtime)
set_target_properties(gpcomp_runtime PROPERTIES EXPORT_NAME runtime OUTPUT_NAME gpcomp_runtime)
target_include_directories(gpcomp_runtime PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(gpcomp_runtime PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)
target_compile_options(gpcomp_runtime PRIVATE ${GPCOMP_WARNINGS})
target_compile_definitions(gpcomp_runtime PUBLIC ${GPCOMP_EIGEN_ABI})
set_source_files_properties(src/runtime/version.cpp PROPERTIES COMPILE_DEFINITIONS GPCOMP_VERSION="${PROJECT_VERSION}")
target_compile_features(gpcomp_runtime PUBLIC cxx_std_20)
# The same objects as a shared library, libgpcomp_runtime.so, for the C API's foreign callers
# (Python ctypes, MATLAB loadlibrary, Simulink S-functions).
add_library(gpcomp_runtime_shared SHARED $<TARGET_OBJECTS:gpcomp_runtime>)
add_library(gpcomp::runtime_shared ALIAS gpcomp_runtime_shared)
set_target_properties(gpcomp_runtime_shared PROPERTIES EXPORT_NAME runtime_shared OUTPUT_NAME gpcomp_runtime
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_include_directories(gpcomp_runtime_shared PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(gpcomp_runtime_shared PRIVATE Threads::Threads)

# ---------------------------------------------------------------- table library
# The one table type (named numeric columns) and CSV reading and writing, below train, sim and
# dynamics. Eigen and the runtime (for gpcomp::Error) only.
add_library(gpcomp_table
  src/table/csv.cpp
  src/table/table.cpp
)
add_library(gpcomp::table ALIAS gpcomp_table)
set_target_properties(gpcomp_table PROPERTIES EXPORT_NAME table)
target_include_directories(gpcomp_table PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(gpcomp_table PUBLIC gpcomp_runtime Eigen3::Eigen)
target_compile_options(gpcomp_table PRIVATE ${GPCOMP_WARNINGS})

# ---------------------------------------------------------------- training library
add_library(gpcomp_train
  src/train/dataset.cpp
  src/train/cholesky.cpp
  src/train/kernel_matrix.cpp
  src/train/row_split.cpp
  src/train/standardization.cpp
  src/train/basis.cpp
  src/train/exact_gp.cpp
  src/train/training_region.cpp
  src/train/cross_kernel.cpp
  src/train/sparse_gp.cpp
  src/train/inducing.cpp
  src/train/fit.cpp
  src/train/fit_objective.cpp
  src/train/fit_report.cpp
  src/train/online_retraining.cpp
  src/train/evaluation.cpp
  src/train/optimizer.cpp
  src/train/prior.cpp
  src/train/rigid_body_basis.cpp
  src/train/metrics.cpp
  src/train/cross_validation.cpp
  src/train/error_bound.cpp
  src/train/time_series.cpp
  src/train/thinning.cpp
  src/train/correlated_noise.cpp
  src/train/model_selection.cpp
  src/train/series_fit.cpp
)
add_library(gpcomp::train ALIAS gpcomp_train)
add_library(gpcomp::gpcomp ALIAS gpcomp_train)  # its earlier name, kept so that consumers do not break
set_target_properties(gpcomp_train PROPERTIES EXPORT_NAME train)
target_include_directories(gpcomp_train PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(gpcomp_train PRIVATE ${GPCOMP_LAPACKE_INCLUDE_DIR})
target_link_libraries(gpcomp_train
  PUBLIC gpcomp_runtime gpcomp_table Ceres::ceres NLopt::nlopt Threads::Threads
  PRIVATE ${GPCOMP_LAPACKE_LIBRARY} ${LAPACK_LIBRARIES} ${BLAS_LIBRARIES})
target_compile_options(gpcomp_train PRIVATE ${GPCOMP_WARNINGS})

# ---------------------------------------------------------------- simulation library
# Plants, nominal models and trajectories used by gp-sim and the closed-loop tests. Eigen and
# gpcomp_table (its data sets are Tables); it knows nothing of the GP code.
add_library(gpcomp_sim
  src/sim/closed_loop.cpp
  src/sim/dataset_generation.cpp
  src/sim/pendulum.cpp
  src/sim/planar2.cpp
  src/sim/plant_loop.cpp
  src/sim/trajectory.cpp
  src/sim/tracking_certificate.cpp
  src/sim/certificate.cpp
)
add_library(gpcomp::sim ALIAS gpcomp_sim)
set_target_properties(gpcomp_sim PROPERTIES EXPORT_NAME sim)
target_include_directories(gpcomp_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(gpcomp_sim PUBLIC gpcomp_table Eigen3::Eigen)
target_compile_definitions(gpcomp_sim PUBLIC ${GPCOMP_EIGEN_ABI})
# The bundled datasets must come out bit for bit the same in every build type (the sanitizer build
# runs at -O1): no fused multiply-adds chosen by the optimiser, whose choice depends on -O level.
target_compile_options(gpcomp_sim PRIVATE -ffp-contract=off)
target_compile_options(gpcomp_sim PRIVATE ${GPCOMP_WARNINGS})

# ---------------------------------------------------------------- nominal dynamics library
# URDF chains through KDL's recursive Newton-Euler solver, differentiation filters for logs, and
# the log -> residual data set step. KDL and urdfdom stay private: the public headers use Eigen
# only. Never linked into gpcomp_runtime.
add_library(gpcomp_dynamics
  src/dynamics/convention_check.cpp
  src/dynamics/differentiation.cpp
  src/dynamics/kdl_chain.cpp
  src/dynamics/residual_log.cpp
  src/dynamics/urdf_chain.cpp
)
# kdl_chain.cpp shares KDL's Eigen containers with liborocos-kdl.so, which Debian builds with
# Eigen's default 16-byte alignment; nothing Eigen leaves that file (src/dynamics/kdl_chain.hpp).
set_source_files_properties(src/dynamics/kdl_chain.cpp PROPERTIES
  COMPILE_OPTIONS "-UEIGEN_MAX_ALIGN_BYTES;-DEIGEN_MAX_ALIGN_BYTES=16")
add_library(gpcomp::dynamics ALIAS gpcomp_dynamics)
set_target_properties(gpcomp_dynamics PROPERTIES EXPORT_NAME dynamics)
target_include_directories(gpcomp_dynamics PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(gpcomp_dynamics SYSTEM PRIVATE ${GPCOMP_KDL_INCLUDE_DIR})
target_link_libraries(gpcomp_dynamics
  PUBLIC gpcomp_runtime gpcomp_table
  PRIVATE ${GPCOMP_KDL_LIBRARY} urdfdom::urdfdom_model)
target_compile_options(gpcomp_dynamics PRIVATE ${GPCOMP_WARNINGS})

# ---------------------------------------------------------------- bag library
# ROS 2 bags as robot logs: rosbag2's sqlite3 and MCAP storages and sensor_msgs/msg/JointState
# in CDR, turned into the table gp-residual reads. Its dependencies stay private (Debian:
# libsqlite3-dev, liblz4-dev, libzstd-dev, libyaml-cpp-dev); the public headers use Eigen only.
# Used by gp-residual; not installed yet.
find_package(SQLite3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GPCOMP_LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(GPCOMP_ZSTD REQUIRED IMPORTED_TARGET libzstd)
add_library(gpcomp_bag
  src/bag/bag.cpp
  src/bag/joint_state_cdr.cpp
  src/bag/joint_state_log.cpp
  src/bag/mcap_storage.cpp
  src/bag/sqlite_storage.cpp
)
add_library(gpcomp::bag ALIAS gpcomp_bag)
target_include_directories(gpcomp_bag PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(gpcomp_bag
  PUBLIC gpcomp_runtime gpcomp_table
  PRIVATE SQLite::SQLite3 yaml-cpp PkgConfig::GPCOMP_LZ4 PkgConfig::GPCOMP_ZSTD)
target_compile_options(gpcomp_bag PRIVATE ${GPCOMP_WARNINGS})

# ---------------------------------------------------------------- options library
# The fit, cross-validation, log -> residual and tracking settings as a user writes them (text, numbers, defaults) and their
# parsing into the typed options, for the front ends: the tools bind their flags to them, the
# Python package its keywords. No CLI11. An object library, so that its objects sit on each
# front end's link line where fit_flags.cpp did (tools/common/CMakeLists.txt says why that order
# matters); not installed.
add_library(gpcomp_options OBJECT
  src/options/fit_settings.cpp
  src/options/residual_settings.cpp
  src/options/parameter_values.cpp
  src/options/setting_names.cpp
  src/options/tracking_settings.cpp
  src/options/series_settings.cpp
)
add_library(gpcomp::options ALIAS gpcomp_options)
target_link_libraries(gpcomp_options PUBLIC gpcomp_train gpcomp_dynamics gpcomp_sim gpcomp_bag)
target_compile_options(gpcomp_options PRIVATE ${GPCOMP_WARNINGS})

# ---------------------------------------------------------------- tools, tests, benchmarks
if(GPCOMP_BUILD_TOOLS)
  find_package(CLI11 REQUIRED)  # the tools' command-line parser
endif()
if(GPCOMP_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(GPCOMP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GPCOMP_BUILD_BENCHMARKS)
  add_subdirectory(tools/bench)
endif()
if(GPCOMP_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
if(GPCOMP_PYTHON)
  add_subdirectory(python)
endif()
# The documentation site into build/docs/html (tools/build-docs.sh; the docs group of packages).
add_custom_target(docs COMMAND bash ${PROJECT_SOURCE_DIR}/tools/build-docs.sh ${PROJECT_BINARY_DIR}
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} USES_TERMINAL)

# ---------------------------------------------------------------- install + package config
# One export set per library, so that a controller can find_package(gpcomp COMPONENTS runtime) on
# a machine without Ceres or NLopt.
install(TARGETS gpcomp_runtime gpcomp_runtime_shared EXPORT gpcompRuntimeTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS gpcomp_table EXPORT gpcompTableTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS gpcomp_train EXPORT gpcompTrainingTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS gpcomp_dynamics EXPORT gpcompDynamicsTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS gpcomp_sim EXPORT gpcompSimTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/gpcomp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT gpcompRuntimeTargets NAMESPACE gpcomp:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gpcomp)
install(EXPORT gpcompTableTargets NAMESPACE gpcomp:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gpcomp)
install(EXPORT gpcompTrainingTargets NAMESPACE gpcomp:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gpcomp)
install(EXPORT gpcompDynamicsTargets NAMESPACE gpcomp:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gpcomp)
install(EXPORT gpcompSimTargets NAMESPACE gpcomp:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gpcomp)
configure_package_config_file(cmake/gpcompConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/gpcompConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gpcomp)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/gpcompConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/gpcompConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/gpcompConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/gpcomp)
install(DIRECTORY datasets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/gpcomp/datasets FILES_MATCHING PATTERN "*.csv" PATTERN "*.md" PATTERN "*.urdf")
