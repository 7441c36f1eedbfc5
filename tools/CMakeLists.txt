# Command-line tools. Each tool lives in tools/<name>/.

# With GPCOMP_MPI, a tool that runs under mpirun (gp-fit, gp-cv): MPI last on the link line and
# in a file of its own, so that the fit's arithmetic keeps the copies of Eigen's kernels the
# one-process build links, and both write the same model bytes.
function(gpcomp_tool_with_mpi target)
  if(GPCOMP_MPI)
    find_package(MPI REQUIRED COMPONENTS CXX)
    target_sources(${target} PRIVATE ${PROJECT_SOURCE_DIR}/tools/common/mpi_row_split.cpp)
    target_link_libraries(${target} PRIVATE MPI::MPI_CXX)
    target_compile_definitions(${target} PRIVATE GPCOMP_WITH_MPI=1)
  endif()
endfunction()

add_subdirectory(common)
add_subdirectory(gp-sim)
add_subdirectory(gp-fit)
add_subdirectory(gp-eval)
add_subdirectory(gp-cv)
add_subdirectory(gp-residual)
