# rowflow_adjoint: gradients of the forward model (issue 4). So far the
# objective parser and central finite differences; the tangent-linear and
# adjoint sweeps come next.
add_library(rowflow_adjoint STATIC objective.cc finite_difference.cc)
target_link_libraries(rowflow_adjoint PUBLIC rowflow_solver)

foreach(name objective_test finite_difference_test)
  rowflow_add_test(${name} ${name}.cc unit)
  target_link_libraries(${name} PRIVATE rowflow_adjoint)
endforeach()
