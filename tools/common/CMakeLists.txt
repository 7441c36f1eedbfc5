# What the tools share beyond headers: the HTML report machinery (gnuplot, SVG inlining, the
# report folder), used by gp-eval and gp-cv.
add_library(gpcomp_tool_report STATIC html_report.cpp)
target_include_directories(gpcomp_tool_report PUBLIC ${PROJECT_SOURCE_DIR}/tools)
target_link_libraries(gpcomp_tool_report PUBLIC gpcomp_runtime CLI11::CLI11)
target_compile_options(gpcomp_tool_report PRIVATE ${GPCOMP_WARNINGS})
