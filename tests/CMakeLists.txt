find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per test file, so a test binary builds and runs on its own
# (cmake --build build --target test_csv && ./build/tests/test_csv).
file(GLOB GPCOMP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
function(gpcomp_test_settings target)
  target_link_libraries(${target} PRIVATE gpcomp_train gpcomp_sim gpcomp_dynamics GTest::gtest GTest::gtest_main)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${target} PRIVATE ${GPCOMP_WARNINGS} ${GPCOMP_PROGRAM_FLAGS_LIST})
  target_compile_definitions(${target} PRIVATE
    GPCOMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    GPCOMP_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    GPCOMP_BINARY_DIR="${PROJECT_BINARY_DIR}")
endfunction()
# They share one precompiled header of the heavy third-party headers (Eigen, GoogleTest, JSON):
# parsing them took about 5 s per test file, twice per test command. Its owner is an empty
# program (gtest_main's, no tests) with the tests' settings, so that building one test program
# builds no other (the ThreadSanitizer stage of tools/run-tests.sh builds a few).
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/test_pch.cpp CONTENT "// The owner of the tests' precompiled header.\n")
add_executable(gpcomp_test_pch ${CMAKE_CURRENT_BINARY_DIR}/test_pch.cpp)  # an executable: -fPIE, as the tests
gpcomp_test_settings(gpcomp_test_pch)
target_precompile_headers(gpcomp_test_pch PRIVATE <Eigen/Dense> <gtest/gtest.h> <nlohmann/json.hpp> <functional>
                          <memory> <random> <string> <vector>)
foreach(source ${GPCOMP_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_precompile_headers(${name} REUSE_FROM gpcomp_test_pch)
  gpcomp_test_settings(${name})
  # Labelled with the program's name: ctest -L '^test_fit$' runs one program's tests.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${name})
endforeach()

# The fuzz regressions call the options library's bounds / prior / initial-value parsers.
target_link_libraries(test_fuzz_regressions PRIVATE gpcomp_options)
target_link_libraries(test_options PRIVATE gpcomp_options)
target_link_libraries(test_series_fit PRIVATE gpcomp_options)
# test_bag reads ROS 2 bags and the bag settings of the options library.
target_link_libraries(test_bag PRIVATE gpcomp_bag gpcomp_options)
# test_csv runs the differential check of the CSV number rule (fuzz/csv_number_oracle.hpp).
target_include_directories(test_csv PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)

# find_package(gpcomp) from an installed tree: install this build into a prefix inside the build
# directory, configure and build tests/consumer against it, then run its programs. Skipped
# under the sanitizers, whose runtime the consumer would not link.
if(NOT GPCOMP_SANITIZE)
  set(consumer_prefix ${PROJECT_BINARY_DIR}/consumer/prefix)
  set(consumer_build ${PROJECT_BINARY_DIR}/consumer/build)
  add_test(NAME consumer.install
    COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${consumer_prefix})
  add_test(NAME consumer.configure
    COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/consumer -B ${consumer_build}
            -DCMAKE_PREFIX_PATH=${consumer_prefix} -DCMAKE_BUILD_TYPE=Release)
  add_test(NAME consumer.build COMMAND ${CMAKE_COMMAND} --build ${consumer_build})
  add_test(NAME consumer.fit COMMAND ${consumer_build}/training_consumer ${consumer_build}/model.json)
  add_test(NAME consumer.predict COMMAND ${consumer_build}/runtime_consumer ${consumer_build}/model.json)
  add_test(NAME consumer.dynamics COMMAND ${consumer_build}/dynamics_consumer ${CMAKE_CURRENT_SOURCE_DIR}/data/pendulum_nominal.urdf)
  add_test(NAME consumer.sim COMMAND ${consumer_build}/sim_consumer)
  add_test(NAME consumer.table COMMAND ${consumer_build}/table_consumer)
  add_test(NAME consumer.fit_old_name COMMAND ${consumer_build}/training_consumer_old_name ${consumer_build}/model_old_name.json)
  set_tests_properties(consumer.install PROPERTIES FIXTURES_SETUP consumer_installed)
  set_tests_properties(consumer.configure PROPERTIES FIXTURES_REQUIRED consumer_installed FIXTURES_SETUP consumer_configured)
  set_tests_properties(consumer.build PROPERTIES FIXTURES_REQUIRED consumer_configured FIXTURES_SETUP consumer_built)
  set_tests_properties(consumer.fit PROPERTIES FIXTURES_REQUIRED consumer_built FIXTURES_SETUP consumer_model)
  set_tests_properties(consumer.predict PROPERTIES FIXTURES_REQUIRED consumer_model)
  set_tests_properties(consumer.dynamics consumer.sim consumer.table consumer.fit_old_name PROPERTIES FIXTURES_REQUIRED consumer_built)
endif()

# No function in src/, tools/ or python/ over 120 lines (clang-tidy over compile_commands.json,
# about five minutes of two cores): in the Release build only, where every file is compiled.
find_program(GPCOMP_RUN_CLANG_TIDY run-clang-tidy)
if(GPCOMP_RUN_CLANG_TIDY AND NOT GPCOMP_SANITIZE AND NOT GPCOMP_TSAN AND NOT GPCOMP_BUILD_FUZZERS)
  add_test(NAME lint.function_size COMMAND bash ${PROJECT_SOURCE_DIR}/tools/check-function-size.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(lint.function_size PROPERTIES LABELS lint PROCESSORS 2 TIMEOUT 1200)
endif()

# The documentation site, in the Release build with the tools and the Python package: its build
# (tools/build-docs.sh: sphinx-build -W), its flags against the tools' --help, the runnable blocks
# of the getting-started, how-to and reference pages (and every Python block of the site runnable
# or saying why not), the checkers themselves on pages made to fail, and the site in headless
# Chromium. Skipped (77) where
# the docs packages (tools/install-deps.sh docs) or Chromium are not installed.
if(GPCOMP_BUILD_TOOLS AND GPCOMP_PYTHON AND NOT GPCOMP_SANITIZE AND NOT GPCOMP_TSAN AND NOT GPCOMP_BUILD_FUZZERS)
  set(docs_site ${CMAKE_CURRENT_BINARY_DIR}/docs_site)
  add_test(NAME docs.build COMMAND ${CMAKE_COMMAND} -E env GPCOMP_DOCS_DIR=${docs_site}
           bash ${PROJECT_SOURCE_DIR}/tools/build-docs.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(docs.build PROPERTIES FIXTURES_SETUP docs_site SKIP_RETURN_CODE 77 TIMEOUT 600)
  add_test(NAME docs.flags COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/docs/check_flags.py --build ${PROJECT_BINARY_DIR})
  add_test(NAME docs.runnable_blocks
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/docs/run_blocks.py --build ${PROJECT_BINARY_DIR}
                   --work ${CMAKE_CURRENT_BINARY_DIR}/docs_blocks --python-checked ${PROJECT_SOURCE_DIR}/docs
                   ${PROJECT_SOURCE_DIR}/docs/getting-started ${PROJECT_SOURCE_DIR}/docs/how-to
                   ${PROJECT_SOURCE_DIR}/docs/reference)
  set_tests_properties(docs.runnable_blocks PROPERTIES TIMEOUT 900)
  add_test(NAME docs.checkers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/docs_checkers.sh ${PROJECT_SOURCE_DIR}
                                      ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/docs_checkers)
  add_test(NAME docs.chromium COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/docs_chromium.sh ${docs_site}/html
                                      ${CMAKE_CURRENT_BINARY_DIR}/docs_chromium)
  set_tests_properties(docs.chromium PROPERTIES FIXTURES_REQUIRED docs_site SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()

# Command-line behaviour of the tools.
if(GPCOMP_BUILD_TOOLS)
  add_test(NAME cli.gp_fit
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/gp_fit_cli.sh $<TARGET_FILE:gp-fit> ${PROJECT_SOURCE_DIR}/datasets
            ${CMAKE_CURRENT_BINARY_DIR}/cli_gp_fit)
  add_test(NAME cli.gp_cv
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/gp_cv_cli.sh $<TARGET_FILE:gp-cv> ${PROJECT_SOURCE_DIR}/datasets
            ${CMAKE_CURRENT_BINARY_DIR}/cli_gp_cv)
  set_tests_properties(cli.gp_cv PROPERTIES FIXTURES_SETUP gp_cv_report)
  add_test(NAME cli.gp_sim
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/gp_sim_cli.sh $<TARGET_FILE:gp-sim> $<TARGET_FILE:gp-fit>
            ${PROJECT_SOURCE_DIR}/datasets ${CMAKE_CURRENT_BINARY_DIR}/cli_gp_sim ${CMAKE_CURRENT_SOURCE_DIR}/data
            $<TARGET_FILE:gp-eval>)
  add_test(NAME cli.gp_residual
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/gp_residual_cli.sh $<TARGET_FILE:gp-residual> $<TARGET_FILE:gp-sim>
            ${CMAKE_CURRENT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/cli_gp_residual)
  set_tests_properties(cli.gp_residual PROPERTIES FIXTURES_SETUP gp_residual_report)
  add_test(NAME cli.gp_residual_bag
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/gp_residual_bag_cli.sh $<TARGET_FILE:gp-residual>
            ${CMAKE_CURRENT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/cli_gp_residual_bag)
  add_test(NAME cli.quickstart
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/quickstart_cli.sh ${PROJECT_SOURCE_DIR}/tools/quickstart.sh $<TARGET_FILE:gp-fit>
            $<TARGET_FILE:gp-eval> $<TARGET_FILE:gp-sim> ${CMAKE_CURRENT_BINARY_DIR}/cli_quickstart)
  add_test(NAME cli.conventions
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/conventions_cli.sh $<TARGET_FILE:gp-fit> $<TARGET_FILE:gp-cv>
            $<TARGET_FILE:gp-eval> $<TARGET_FILE:gp-sim> $<TARGET_FILE:gp-residual> ${PROJECT_SOURCE_DIR}/datasets
            ${CMAKE_CURRENT_BINARY_DIR}/cli_conventions)
  add_test(NAME cli.gp_eval
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/gp_eval_cli.sh $<TARGET_FILE:gp-eval> $<TARGET_FILE:gp-fit>
            ${PROJECT_SOURCE_DIR}/datasets ${CMAKE_CURRENT_BINARY_DIR}/cli_gp_eval)
  set_tests_properties(cli.gp_eval PROPERTIES FIXTURES_SETUP gp_eval_report)
  if(GPCOMP_MPI)
    # mpirun -np 1, 2, 3 on this machine (--oversubscribe): the same model bytes as a plain run.
    add_test(NAME cli.gp_fit_mpi
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/gp_fit_mpi.sh $<TARGET_FILE:gp-fit> ${PROJECT_SOURCE_DIR}/datasets
              ${CMAKE_CURRENT_BINARY_DIR}/cli_gp_fit_mpi)
    set_tests_properties(cli.gp_fit_mpi PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
    # gp-cv's fits spread over mpirun -np 1, 2, 3: the same report and model bytes as a plain run.
    add_test(NAME cli.gp_cv_mpi
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/gp_cv_mpi.sh $<TARGET_FILE:gp-cv> ${PROJECT_SOURCE_DIR}/datasets
              ${CMAKE_CURRENT_BINARY_DIR}/cli_gp_cv_mpi)
    set_tests_properties(cli.gp_cv_mpi PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
  endif()
  # The reports in headless Chromium; skipped (exit 77) where Chromium is not installed.
  add_test(NAME cli.gp_eval_chromium
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/report_chromium.sh ${CMAKE_CURRENT_BINARY_DIR}/cli_gp_eval/rep
            ${CMAKE_CURRENT_BINARY_DIR}/cli_gp_eval_chromium
            "prediction and 2-sigma band vs measured" "parity, predicted vs measured" "error histogram"
            "calibration, empirical vs nominal coverage")
  set_tests_properties(cli.gp_eval_chromium PROPERTIES FIXTURES_REQUIRED gp_eval_report SKIP_RETURN_CODE 77 TIMEOUT 300)
  add_test(NAME cli.gp_cv_chromium
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/report_chromium.sh ${CMAKE_CURRENT_BINARY_DIR}/cli_gp_cv/rep
            ${CMAKE_CURRENT_BINARY_DIR}/cli_gp_cv_chromium
            "residual_1: CV MSLL per kernel" "residual_1: CV SMSE per kernel" "residual_1: MSLL per fold"
            "residual_1: SMSE per fold" "residual_2: CV MSLL per kernel" "residual_2: SMSE per fold"
            "se_ard + linear" "Ranking")
  set_tests_properties(cli.gp_cv_chromium PROPERTIES FIXTURES_REQUIRED gp_cv_report SKIP_RETURN_CODE 77 TIMEOUT 300)
  add_test(NAME cli.gp_residual_chromium
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/report_chromium.sh ${CMAKE_CURRENT_BINARY_DIR}/cli_gp_residual/rep
            ${CMAKE_CURRENT_BINARY_DIR}/cli_gp_residual_chromium
            "joint1: tau_1 against the nominal torque" "joint2: tau_2 under the suggested mapping" "Convention check")
  set_tests_properties(cli.gp_residual_chromium PROPERTIES FIXTURES_REQUIRED gp_residual_report SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()

# The C API from C: test_c_api.c is compiled as C99 against the runtime only, on the committed
# fixture model (regenerate: bench_predict --write-fixture=tests/data/c_api_model.json). The
# ctypes example runs on the same model through the shared library (not under the sanitizers:
# an instrumented library cannot be loaded into an uninstrumented Python).
add_executable(test_c_api test_c_api.c)
target_link_libraries(test_c_api PRIVATE gpcomp_runtime)
target_compile_options(test_c_api PRIVATE ${GPCOMP_WARNINGS})
set_target_properties(test_c_api PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
add_dependencies(test_c_api gpcomp_runtime_shared)
add_test(NAME c_api COMMAND test_c_api ${CMAKE_CURRENT_SOURCE_DIR}/data/c_api_model.json
  ${CMAKE_CURRENT_BINARY_DIR}/c_api_corrupt_model.json)
find_program(GPCOMP_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(GPCOMP_PYTHON3 NAMES python3)
if(GPCOMP_PYTHON3 AND NOT GPCOMP_SANITIZE)
  add_test(NAME ctypes_example COMMAND ${GPCOMP_PYTHON3} ${PROJECT_SOURCE_DIR}/tools/examples/ctypes_predict.py
    --library $<TARGET_FILE:gpcomp_runtime_shared> ${CMAKE_CURRENT_SOURCE_DIR}/data/c_api_model.json)
endif()

# Every fuzz target's seeds, committed corpus and past findings, replayed through the target's own code
# and checks (fuzz/replay_main.cpp instead of libFuzzer), so that the Release and sanitizer builds
# run them too: a finding turned into a file under fuzz/regressions/<target>/ stays a test.
include(${PROJECT_SOURCE_DIR}/fuzz/targets.cmake)
foreach(name ${GPCOMP_FUZZ_TARGETS})
  add_executable(replay_${name} ${PROJECT_SOURCE_DIR}/fuzz/${name}.cpp ${PROJECT_SOURCE_DIR}/fuzz/replay_main.cpp)
  gpcomp_link_fuzz_target(replay_${name} ${name} gpcomp_train)
  target_compile_options(replay_${name} PRIVATE ${GPCOMP_PROGRAM_FLAGS_LIST})
  add_test(NAME fuzz_replay.${name}
    COMMAND replay_${name} ${PROJECT_SOURCE_DIR}/fuzz/seeds/${name} ${PROJECT_SOURCE_DIR}/fuzz/corpus/${name}
            ${PROJECT_SOURCE_DIR}/fuzz/regressions/${name})
  # fuzz/lsan.supp: urdfdom's own leak on URDFs with loops of links, one of the regressions.
  set_tests_properties(fuzz_replay.${name} PROPERTIES ENVIRONMENT LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/fuzz/lsan.supp)
endforeach()
target_link_libraries(replay_fuzz_fit_flags PRIVATE gpcomp_options)  # the parameter values (TRAIN above)
