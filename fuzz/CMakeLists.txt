# libFuzzer targets, one per parser of untrusted text (GPCOMP_BUILD_FUZZERS, clang, ASan + UBSan).
# Each takes one input and throws nothing but gpcomp::Error: any other exception, a crash, a
# sanitizer report, a hang or a leak is a finding. Seeds: corpus/<target>/ (make_corpus writes the
# model seeds). By hand: build-fuzz/fuzz/fuzz_csv -max_total_time=600 my_corpus fuzz/corpus/fuzz_csv
# (new inputs go to the first folder; keep it outside the source tree).
set(GPCOMP_FUZZERS fuzz_csv fuzz_kernel_spec fuzz_model_json fuzz_model_cbor fuzz_fit_flags)
foreach(name ${GPCOMP_FUZZERS})
  add_executable(${name} ${name}.cpp)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_options(${name} PRIVATE ${GPCOMP_WARNINGS})
endforeach()
# The training library's two parsers, from its own sources: the fuzz targets need nothing else of
# it, and building all of it (Eigen-heavy) would more than double the time of this build.
add_library(gpcomp_fuzz_train_parsers STATIC ${PROJECT_SOURCE_DIR}/src/train/csv.cpp ${PROJECT_SOURCE_DIR}/src/train/prior.cpp)
target_link_libraries(gpcomp_fuzz_train_parsers PUBLIC gpcomp_runtime)
target_compile_options(gpcomp_fuzz_train_parsers PRIVATE ${GPCOMP_WARNINGS})
target_link_libraries(fuzz_csv PRIVATE gpcomp_fuzz_train_parsers)
target_link_libraries(fuzz_kernel_spec PRIVATE gpcomp_runtime)
target_link_libraries(fuzz_model_json PRIVATE gpcomp_runtime)
target_link_libraries(fuzz_model_cbor PRIVATE gpcomp_runtime)
# The --bounds, --prior and --init parsers live with the tools (only tools know flag names).
target_include_directories(fuzz_fit_flags PRIVATE ${PROJECT_SOURCE_DIR}/tools)
target_link_libraries(fuzz_fit_flags PRIVATE gpcomp_fuzz_train_parsers)
add_custom_target(fuzzers DEPENDS ${GPCOMP_FUZZERS})

# Writes the model seeds (exact, sod, fitc, vfe; versions 1 to 4; JSON and CBOR) into a folder:
# make_corpus fuzz/corpus. Not a fuzz target; run by hand when the model file format changes.
add_executable(make_corpus make_corpus.cpp)
target_link_libraries(make_corpus PRIVATE gpcomp_runtime)
target_compile_options(make_corpus PRIVATE ${GPCOMP_WARNINGS})
