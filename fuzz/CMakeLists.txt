# libFuzzer targets, one per parser of untrusted input (GPCOMP_BUILD_FUZZERS, clang, ASan + UBSan).
# Each takes one input and throws nothing but gpcomp::Error: any other exception, a crash, a
# sanitizer report, a hang or a leak is a finding. Inputs: seeds/<target>/ (written by hand or by
# make_corpus, kept), corpus/<target>/ (what campaigns found, minimised by tools/fuzz-campaign.sh),
# regressions/<target>/ (past findings). fuzz/run.sh runs them for a
# bounded time; docs/development/testing.md says how to run a campaign.
include(targets.cmake)
# The training library's prior parser and the options library's parameter values, from their own
# sources: the fuzz targets need nothing else of them, and building all of them (Eigen-heavy)
# would more than double the time of this build. (The CSV reader is gpcomp_table's.)
add_library(gpcomp_fuzz_train_parsers STATIC ${PROJECT_SOURCE_DIR}/src/train/prior.cpp
            ${PROJECT_SOURCE_DIR}/src/options/parameter_values.cpp)
target_link_libraries(gpcomp_fuzz_train_parsers PUBLIC gpcomp_runtime gpcomp_table)  # prior.cpp formats with the table library
target_compile_options(gpcomp_fuzz_train_parsers PRIVATE ${GPCOMP_WARNINGS})
foreach(name ${GPCOMP_FUZZ_TARGETS})
  add_executable(${name} ${name}.cpp)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  gpcomp_link_fuzz_target(${name} ${name} gpcomp_fuzz_train_parsers)
endforeach()
add_custom_target(fuzzers DEPENDS ${GPCOMP_FUZZ_TARGETS})

# Writes the model seeds (exact, sod, fitc, vfe; versions 1 to 5; JSON and CBOR) into a folder:
# make_corpus fuzz/seeds. Not a fuzz target; run by hand when the model file format changes.
add_executable(make_corpus make_corpus.cpp)
target_link_libraries(make_corpus PRIVATE gpcomp_runtime)
target_compile_options(make_corpus PRIVATE ${GPCOMP_WARNINGS})
