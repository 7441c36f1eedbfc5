add_executable(gp-eval main.cpp)
target_link_libraries(gp-eval PRIVATE gpcomp CLI11::CLI11)
target_compile_options(gp-eval PRIVATE ${GPCOMP_WARNINGS})
install(TARGETS gp-eval RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
