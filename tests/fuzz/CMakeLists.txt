# Fuzz harnesses of every reader (tests/fuzz/*_fuzz.cc: one
# LLVMFuzzerTestOneInput each) and their seed corpora (corpus/<name>/).
#
# Normal build (ROWFLOW_FUZZ=OFF, gcc or clang): each harness is linked with
# replay_main.cc into fuzz_<name> and replayed over its corpus as the ctest
# fuzz_replay_<name> (label unit): a regression test of every input that
# ever found something.
#
# ROWFLOW_FUZZ=ON (clang; scripts/fuzz): each harness is linked with
# libFuzzer, AddressSanitizer and UndefinedBehaviorSanitizer; the libraries
# must be compiled with -fsanitize=fuzzer-no-link,address,undefined, which
# scripts/fuzz passes through CMAKE_CXX_FLAGS. Target rowflow_fuzz builds
# every harness.
set(ROWFLOW_FUZZ_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(ROWFLOW_FUZZ_BINARY_DIR ${CMAKE_CURRENT_BINARY_DIR})
option(ROWFLOW_FUZZ "Link the fuzz harnesses with libFuzzer and the sanitizers (clang)" OFF)

if(ROWFLOW_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "ROWFLOW_FUZZ=ON needs clang (libFuzzer); configure with CXX=clang++ (scripts/fuzz)")
  endif()
  if(NOT CMAKE_CXX_FLAGS MATCHES "fuzzer-no-link")
    message(WARNING "ROWFLOW_FUZZ=ON without -fsanitize=fuzzer-no-link in CMAKE_CXX_FLAGS: the libraries are not "
                    "instrumented (scripts/fuzz passes it)")
  endif()
endif()

pkg_check_modules(ROWFLOW_FUZZ_NETCDF REQUIRED IMPORTED_TARGET netcdf)

add_custom_target(rowflow_fuzz)

# rowflow_fuzz_harness(NAME LIBRARY...): NAME_fuzz.cc against the libraries.
function(rowflow_fuzz_harness name)
  set(target fuzz_${name})
  if(ROWFLOW_FUZZ)
    add_executable(${target} ${ROWFLOW_FUZZ_SOURCE_DIR}/${name}_fuzz.cc)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  else()
    add_executable(${target} ${ROWFLOW_FUZZ_SOURCE_DIR}/${name}_fuzz.cc ${ROWFLOW_FUZZ_SOURCE_DIR}/replay_main.cc)
    add_test(NAME fuzz_replay_${name} COMMAND ${target} ${ROWFLOW_FUZZ_SOURCE_DIR}/corpus/${name})
    set_tests_properties(fuzz_replay_${name} PROPERTIES LABELS unit TIMEOUT 120)
  endif()
  target_link_libraries(${target} PRIVATE ${ARGN})
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${ROWFLOW_FUZZ_BINARY_DIR})
  target_compile_definitions(${target} PRIVATE ROWFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(rowflow_fuzz ${target})
endfunction()

rowflow_fuzz_harness(case_toml rowflow_solver)
rowflow_fuzz_harness(study_toml rowflow_optimize)
rowflow_fuzz_harness(calibration_study rowflow_calibration rowflow_optimize)
rowflow_fuzz_harness(sensitivity_study rowflow_sensitivity)
rowflow_fuzz_harness(csv_columns rowflow_solver)
rowflow_fuzz_harness(measured_kinematics rowflow_solver)
rowflow_fuzz_harness(force_curve rowflow_solver)
rowflow_fuzz_harness(offset_table rowflow_solver)
rowflow_fuzz_harness(boat_track rowflow_calibration)
rowflow_fuzz_harness(wave_gauges rowflow_calibration)
rowflow_fuzz_harness(wave_frames rowflow_calibration)
rowflow_fuzz_harness(sealed_file rowflow_solver)
rowflow_fuzz_harness(scull_checkpoint rowflow_solver)
rowflow_fuzz_harness(evaluation_line rowflow_optimize)
rowflow_fuzz_harness(evaluation_file rowflow_optimize)

# The generator of the binary and generated seeds (not a test; see its header).
add_executable(fuzz_make_seeds ${ROWFLOW_FUZZ_SOURCE_DIR}/make_seeds.cc)
set_target_properties(fuzz_make_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${ROWFLOW_FUZZ_BINARY_DIR})
target_link_libraries(fuzz_make_seeds PRIVATE rowflow_calibration rowflow_optimize PkgConfig::ROWFLOW_FUZZ_NETCDF)
target_compile_definitions(fuzz_make_seeds PRIVATE ROWFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(ROWFLOW_FUZZ)
  target_link_options(fuzz_make_seeds PRIVATE -fsanitize=address,undefined)
endif()
