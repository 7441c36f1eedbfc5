add_executable(gp-fit main.cpp ../common/fit_flags.cpp)
target_include_directories(gp-fit PRIVATE ${PROJECT_SOURCE_DIR}/tools)
target_link_libraries(gp-fit PRIVATE gpcomp_options gpcomp_train gpcomp_dynamics CLI11::CLI11)
target_compile_options(gp-fit PRIVATE ${GPCOMP_WARNINGS} ${GPCOMP_PROGRAM_FLAGS_LIST})
target_compile_definitions(gp-fit PRIVATE
  GPCOMP_SOURCE_DATASET_DIR="${PROJECT_SOURCE_DIR}/datasets"
  GPCOMP_INSTALLED_DATASET_DIR="${CMAKE_INSTALL_FULL_DATADIR}/gpcomp/datasets")
gpcomp_tool_with_mpi(gp-fit)
install(TARGETS gp-fit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
