# The fuzz targets and what each links: one list for the libFuzzer build (fuzz/CMakeLists.txt)
# and for the test suite's replays of the committed corpora (tests/CMakeLists.txt).
# gpcomp_link_fuzz_target(TARGET NAME TRAIN): TARGET is the program built from fuzz/NAME.cpp;
# TRAIN, the library that provides the prior parser and the options library's parameter values
# (the whole training and options libraries in the test builds, only those two files in the fuzz
# build). The CSV reader is the table library's, gpcomp_table, small enough to link whole.
set(GPCOMP_FUZZ_TARGETS fuzz_csv fuzz_csv_number fuzz_kernel_spec fuzz_model_json fuzz_model_cbor fuzz_fit_flags
    fuzz_residual_log fuzz_urdf_chain fuzz_mcap fuzz_joint_state_cdr)

function(gpcomp_link_fuzz_target target name train)
  if(name MATCHES "^fuzz_(csv|csv_number)$")
    target_link_libraries(${target} PRIVATE gpcomp_table)
  elseif(name STREQUAL "fuzz_fit_flags")
    target_link_libraries(${target} PRIVATE ${train})
  elseif(name STREQUAL "fuzz_residual_log")
    target_link_libraries(${target} PRIVATE gpcomp_dynamics)  # and through it gpcomp_table
  elseif(name MATCHES "^fuzz_(mcap|joint_state_cdr)$")
    target_link_libraries(${target} PRIVATE gpcomp_bag)
  elseif(name STREQUAL "fuzz_urdf_chain")
    target_link_libraries(${target} PRIVATE gpcomp_dynamics)
  else()
    target_link_libraries(${target} PRIVATE gpcomp_runtime)
  endif()
  target_compile_options(${target} PRIVATE ${GPCOMP_WARNINGS})
endfunction()
