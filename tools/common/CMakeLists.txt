# What the tools share beyond headers: the HTML report machinery (gnuplot, SVG inlining, the
# report folder), used by gp-eval and gp-cv. fit_flags.cpp (gp-fit, gp-cv) and the options
# library's objects are compiled into each of them rather than linked as a static library: one
# linking gpcomp re-lists gpcomp_runtime ahead of Ceres on the link line, and then the linker
# keeps other copies of Eigen's inline kernels (those of libceres.a, built for another
# instruction set, or ours), which moves predictions in the last bits. GCC keeps the first copy of an inline function it meets on the link line.
add_library(gpcomp_tool_report STATIC html_report.cpp)
target_include_directories(gpcomp_tool_report PUBLIC ${PROJECT_SOURCE_DIR}/tools)
target_link_libraries(gpcomp_tool_report PUBLIC gpcomp_runtime gpcomp_table CLI11::CLI11)
target_compile_options(gpcomp_tool_report PRIVATE ${GPCOMP_WARNINGS} ${GPCOMP_PROGRAM_FLAGS_LIST})
