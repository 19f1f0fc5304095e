# Benchmarks (not tests): added as they are written.

# Wall time per step and per triangle of the hydrostatic step with a moving
# hull, active set vs Uzawa (plain text table; `--quick` for a smoke run).
add_executable(elevation_step_benchmark elevation_step_benchmark.cc)
target_link_libraries(elevation_step_benchmark PRIVATE rowflow_solver)

# Oblique reflection at the radiation boundary (reported, not a test).
add_executable(radiation_reflection radiation_reflection.cc)
target_link_libraries(radiation_reflection PRIVATE rowflow_solver)

# Wall time of 10 strokes of the default quad, flow and surge-only modes.
add_executable(scull_benchmark scull_benchmark.cc)
target_link_libraries(scull_benchmark PRIVATE rowflow_solver)

# Sinking case at a sequence of mesh sizes: deck-height error and its order.
add_executable(sinking_refinement sinking_refinement.cc)
target_link_libraries(sinking_refinement PRIVATE rowflow_solver)

# Forward run, tangent sweep, adjoint gradient and finite differences of the
# quad: the gradients' cost ratios, checkpoint settings and peak memory.
add_executable(gradient_benchmark gradient_benchmark.cc)
target_link_libraries(gradient_benchmark PRIVATE rowflow_adjoint)

# The default study with each algorithm, gradient-based against
# derivative-free: evaluations and forward-equivalents to converge.
add_executable(study_benchmark study_benchmark.cc)
target_link_libraries(study_benchmark PRIVATE rowflow_optimize)

# The non-hydrostatic correction's cost per triangle-step against the
# hydrostatic step on the same mesh, and its solve statistics.
add_executable(nonhydrostatic_benchmark nonhydrostatic_benchmark.cc)
target_link_libraries(nonhydrostatic_benchmark PRIVATE rowflow_solver)

# Growth per step of the flow step's tangent about the boat-fixed free
# stream, on a case's mesh (power iteration; adjoint/stream_stability.h).
add_executable(stream_stability stream_stability.cc)
target_link_libraries(stream_stability PRIVATE rowflow_adjoint)

# Wall time per triangle-step of the smoothing and MacCormack
# semi-Lagrangian forms on one case, in the same run.
add_executable(semi_lagrangian_cost semi_lagrangian_cost.cc)
target_link_libraries(semi_lagrangian_cost PRIVATE rowflow_solver)
