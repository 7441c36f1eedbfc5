add_executable(gp-sim main.cpp)
target_link_libraries(gp-sim PRIVATE gpcomp_sim gpcomp_runtime CLI11::CLI11)
target_compile_options(gp-sim PRIVATE ${GPCOMP_WARNINGS})
install(TARGETS gp-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
