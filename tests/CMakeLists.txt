find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per test file, so a test binary builds and runs on its own
# (cmake --build build --target test_csv && ./build/tests/test_csv).
file(GLOB GPCOMP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(source ${GPCOMP_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE gpcomp gpcomp_sim GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${GPCOMP_WARNINGS})
  target_compile_definitions(${name} PRIVATE
    GPCOMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    GPCOMP_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    GPCOMP_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endforeach()
