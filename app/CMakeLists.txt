# The rowflow executable: one binary, subcommands.
add_executable(rowflow rowflow_main.cc simulate_command.cc gradient_command.cc optimize_command.cc
  synthesize_command.cc calibrate_command.cc sensitivity_command.cc)
target_link_libraries(rowflow PRIVATE rowflow_solver rowflow_adjoint rowflow_optimize rowflow_calibration
  rowflow_sensitivity rowflow_batch CLI11::CLI11)
