# Command-line tools. Each tool lives in tools/<name>/.
add_subdirectory(common)
add_subdirectory(gp-sim)
add_subdirectory(gp-fit)
add_subdirectory(gp-eval)
add_subdirectory(gp-cv)
add_subdirectory(gp-residual)
