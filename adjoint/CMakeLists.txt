# rowflow_adjoint: gradients of the forward model: the objective parser,
# central finite differences, the checkpointed reverse sweep, and the
# tangent-linear and adjoint steps of the coupled model.
add_library(rowflow_adjoint STATIC objective.cc finite_difference.cc checkpointed_sweep.cc
  body_step_linearization.cc flow_step_linearization.cc
  hull_coupling_linearization.cc scull_step_linearization.cc run_outputs_linearization.cc
  scull_sweep.cc sweep_gradient.cc crew_linearization.cc nonhydrostatic_linearization.cc
  crew_drive_linearization.cc stream_stability.cc)
target_link_libraries(rowflow_adjoint PUBLIC rowflow_solver)

foreach(name objective_test finite_difference_test checkpointed_sweep_test
    body_step_linearization_test flow_step_linearization_test
    scull_step_linearization_test scull_sweep_test crew_linearization_test sweep_gradient_test
    dynamic_oars_linearization_test stream_stability_test)
  rowflow_add_test(${name} ${name}.cc unit)
  target_link_libraries(${name} PRIVATE rowflow_adjoint)
endforeach()
