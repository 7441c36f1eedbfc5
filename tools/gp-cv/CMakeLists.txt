add_executable(gp-cv main.cpp ../common/fit_flags.cpp)
target_include_directories(gp-cv PRIVATE ${PROJECT_SOURCE_DIR}/tools)
target_link_libraries(gp-cv PRIVATE gpcomp_options gpcomp_train gpcomp_tool_report gpcomp_dynamics CLI11::CLI11)
target_compile_options(gp-cv PRIVATE ${GPCOMP_WARNINGS} ${GPCOMP_PROGRAM_FLAGS_LIST})
target_compile_definitions(gp-cv PRIVATE
  GPCOMP_SOURCE_DATASET_DIR="${PROJECT_SOURCE_DIR}/datasets"
  GPCOMP_INSTALLED_DATASET_DIR="${CMAKE_INSTALL_FULL_DATADIR}/gpcomp/datasets")
gpcomp_tool_with_mpi(gp-cv)
install(TARGETS gp-cv RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
