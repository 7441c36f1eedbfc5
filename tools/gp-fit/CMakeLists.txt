add_executable(gp-fit main.cpp ../common/fit_flags.cpp)
target_include_directories(gp-fit PRIVATE ${PROJECT_SOURCE_DIR}/tools)
target_link_libraries(gp-fit PRIVATE gpcomp gpcomp_dynamics CLI11::CLI11)
target_compile_options(gp-fit PRIVATE ${GPCOMP_WARNINGS} ${GPCOMP_PROGRAM_FLAGS_LIST})
target_compile_definitions(gp-fit PRIVATE
  GPCOMP_SOURCE_DATASET_DIR="${PROJECT_SOURCE_DIR}/datasets"
  GPCOMP_INSTALLED_DATASET_DIR="${CMAKE_INSTALL_FULL_DATADIR}/gpcomp/datasets")
if(GPCOMP_MPI)
  # MPI last on the link line and in a file of its own: the fit's arithmetic keeps the copies of
  # Eigen's kernels the one-process build links, so both write the same model bytes.
  find_package(MPI REQUIRED COMPONENTS CXX)
  target_sources(gp-fit PRIVATE ../common/mpi_row_split.cpp)
  target_link_libraries(gp-fit PRIVATE MPI::MPI_CXX)
  target_compile_definitions(gp-fit PRIVATE GPCOMP_WITH_MPI=1)
endif()
install(TARGETS gp-fit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
