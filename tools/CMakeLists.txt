# Command-line tools. Each tool lives in tools/<name>/.
find_package(CLI11 REQUIRED)
add_subdirectory(common)
add_subdirectory(gp-sim)
add_subdirectory(gp-fit)
add_subdirectory(gp-eval)
add_subdirectory(gp-cv)
add_subdirectory(gp-residual)
