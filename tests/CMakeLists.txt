# System tests: the verification, at CI size.
function(rowflow_system_test name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE rowflow_solver GTest::gtest_main)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS system)
  rowflow_test_cost(${name})
endfunction()

rowflow_system_test(seiche_test)
rowflow_system_test(long_wave_test)
rowflow_system_test(dispersion_test)
rowflow_system_test(standing_wave_damping_test)
rowflow_system_test(lake_at_rest_test)
rowflow_system_test(volume_conservation_test)
rowflow_system_test(simulate_cli_test)
target_compile_definitions(simulate_cli_test PRIVATE ROWFLOW_BINARY="$<TARGET_FILE:rowflow>")
add_dependencies(simulate_cli_test rowflow)
target_link_libraries(simulate_cli_test PRIVATE rowflow_calibration)
rowflow_system_test(optimize_cli_test)
target_compile_definitions(optimize_cli_test PRIVATE ROWFLOW_BINARY="$<TARGET_FILE:rowflow>")
add_dependencies(optimize_cli_test rowflow)
target_link_libraries(optimize_cli_test PRIVATE rowflow_optimize)
rowflow_system_test(constrained_hydrostatics_test)
rowflow_system_test(contact_solvers_agree_test)
rowflow_system_test(hull_force_sign_test)
rowflow_system_test(free_stream_test)
rowflow_system_test(radiation_test)
rowflow_system_test(convergence_test)
rowflow_system_test(viscosity_test)
rowflow_system_test(scull_free_body_test)
rowflow_system_test(scull_energy_balance_test)
rowflow_system_test(sensitivity_cli_test)
target_compile_definitions(sensitivity_cli_test PRIVATE ROWFLOW_BINARY="$<TARGET_FILE:rowflow>"
  ROWFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(sensitivity_cli_test rowflow)
target_link_libraries(sensitivity_cli_test PRIVATE rowflow_optimize)

# Faults injected into whole runs: a full disk, I/O errors on each output
# (the preloaded io_fault_shim), the output directory's lock, NaN results.
add_library(io_fault_shim SHARED faults/io_fault_shim.cc)
# Never sanitized: it is preloaded into every process of a run, Python too.
target_compile_options(io_fault_shim PRIVATE -Wno-pedantic -fno-sanitize=all)
target_link_libraries(io_fault_shim PRIVATE dl)
rowflow_system_test(fault_injection_test)
target_compile_definitions(fault_injection_test PRIVATE ROWFLOW_BINARY="$<TARGET_FILE:rowflow>"
  ROWFLOW_FAULT_SHIM="$<TARGET_FILE:io_fault_shim>")
add_dependencies(fault_injection_test rowflow io_fault_shim)

# Fuzz harnesses of every reader, replayed over their corpora (tests/fuzz/;
# scripts/fuzz runs them under libFuzzer).
add_subdirectory(fuzz)
