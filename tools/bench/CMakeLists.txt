find_package(benchmark REQUIRED)
# One Google Benchmark program per bench_*.cpp file.
file(GLOB GPCOMP_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(source ${GPCOMP_BENCH_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE gpcomp_train gpcomp_dynamics gpcomp_bag benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE GPCOMP_UR5E_URDF="${PROJECT_SOURCE_DIR}/datasets/urdf/ur5e.urdf")
  target_include_directories(${name} PRIVATE ${GPCOMP_LAPACKE_INCLUDE_DIR})
  target_compile_options(${name} PRIVATE ${GPCOMP_WARNINGS} ${GPCOMP_ARCH_FLAGS})
endforeach()

# A plain program (not a Google Benchmark): gradient against finite differences at a fit's optimum.
add_executable(gradient_at_optimum gradient_at_optimum.cpp)
target_link_libraries(gradient_at_optimum PRIVATE gpcomp_train)
target_compile_options(gradient_at_optimum PRIVATE ${GPCOMP_WARNINGS} ${GPCOMP_ARCH_FLAGS})
