# System tests: the verification of the issues, at CI size.
function(rowflow_system_test name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE rowflow_solver GTest::gtest_main)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS system)
endfunction()

rowflow_system_test(seiche_test)
rowflow_system_test(long_wave_test)
