// Options of the hydrostatic free-surface step (paper eqs. 9, 11-14, section
// 2.4), with documented defaults, units and valid ranges.
#pragma once

#include <string>

namespace rowflow {

struct FlowOptions {
  double gravity_m_s2 = 9.81;
  // Water density: scales lambda (pressure over density) to pascals for hull
  // loads; the flow equations are written per unit density.
  double density_kg_m3 = 1000.0;
  // Still-water depth h of the flat bottom (paper section 2), metres.
  double depth_m = 3.0;
  // Number of z-layers; 1 is the depth-averaged model. Layers are of equal
  // thickness h / N below z = 0; the top layer reaches up to the surface.
  int num_layers = 1;
  // Implicitness of the surface gradient and divergence, in [0.5, 1]. 0.5 is
  // second order and non-dissipative; larger values damp short waves. Under
  // a heaving hull the pressurized cells' head is undamped at 0.5 and was
  // seen to grow on fine meshes (80k triangles); 0.55 was stable in every
  // case run.
  double theta = 0.55;
  // Kinematic eddy viscosities, m^2/s. Horizontal: explicit (vector
  // Laplacian grad div - curl zeta, free slip at walls), sub-cycled for
  // stability. Vertical: implicit (only with num_layers > 1).
  double horizontal_viscosity_m2_s = 0.0;
  double vertical_viscosity_m2_s = 1e-4;
  // Chezy coefficient C, m^0.5/s: nu du/dz = (g / C^2) |u| u at the bottom
  // (section 2.4), semi-implicit. 0 disables bottom friction.
  double chezy_m05_s = 0.0;
  // The bottom speed in that law is regularized, |u| -> sqrt(|u|^2 + u_r^2)
  // with u_r this value (m/s): the quadratic law's |u| has a kink at rest,
  // where the water of a boat-fixed frame's far field sits, which the
  // gradients (adjoint/) cannot differentiate. At 1 mm/s it adds a linear
  // friction of g u_r / C^2 (about 1e-5 m/s at C = 30) below that speed.
  double chezy_regularization_m_s = 1e-3;
  // Semi-Lagrangian back-tracking (eq. 7): Euler sub-steps are chosen so that
  // each moves at most this fraction of the local edge length.
  double backtrack_courant = 0.5;
  // The value at the foot (flow/semi_lagrangian.h): "smoothing" (the default
  // scheme: the P1 interpolant of area-averaged nodal values, which smooths
  // the field at every step even at rest: a standing wave of 32 cells per
  // wavelength keeps 0.62 of its amplitude after 3 periods) or
  // "exact_at_rest" (experimental: the cell's or edge's own value plus the
  // interpolant's change between it and the foot; the same wave keeps 0.999
  // of its amplitude. For the earth frame: in the boat-fixed frame's 6 m/s
  // stream over 3 m it blew up after 3.2 s, as the exact interpolants noted
  // in flow/semi_lagrangian.h did. Not differentiated by the gradients yet)
  // or "maccormack" (experimental: the smoothing value corrected by half its
  // round trip's error, for u and for the correction step's w; the same wave
  // keeps 0.999 of its amplitude per period at 32 cells per wavelength and
  // 0.989 at 16, against 0.825 and 0.465; differentiated). Its stability
  // in a stream depends on explicit_flux_velocity (below): hydrostatic, it
  // needs "advected" (with "edge" the tangent grows 1.0035 per step at
  // 6 m/s); with the correction step it needs "edge" ("advected" blew up
  // at an open boundary within 4 s in the boat-fixed stream and in the
  // earth frame's Kelvin wake).
  std::string semi_lagrangian = "smoothing";
  // With "exact_at_rest": the fraction of the interpolation defect (the
  // value minus the interpolant's there) removed at each step, in [0, 1]
  // (1 is the smoothing form). The incremental form carries the modes the
  // P1 interpolant does not see (grid-scale noise, as the moving hull's
  // contact set sheds behind it) without any damping; a fraction beta
  // damps them by 1 - beta per step and resolved waves at beta times the
  // smoothing form's rate (semi_lagrangian.h).
  double semi_lagrangian_defect_damping = 0.0;
  // The weight of the defect kept at the foot (SemiLagrangian's).
  double SemiLagrangianDefectWeight() const {
    return semi_lagrangian == "exact_at_rest" ? 1.0 - semi_lagrangian_defect_damping : 0.0;
  }
  // The velocity of continuity's explicit (1 - theta) flux at interior
  // edges (eq. 12): "edge" (u^n at the edge, the paper's) or "advected" (the
  // semi-Lagrangian value u^n(X^n) . n with the horizontal viscosity, the
  // velocity the momentum equation carries forward). With "advected" the
  // surface and the momentum see one explicit velocity, which keeps the
  // hydrostatic MacCormack round trip stable in a stream (tangent growth
  // 0.9976 and 0.9968 per step at 6 and 8 m/s, adjoint/stream_stability.h),
  // but not with the correction step (semi_lagrangian above). Open
  // boundaries keep u^n.
  std::string explicit_flux_velocity = "edge";
  bool AdvectedExplicitFlux() const { return explicit_flux_velocity == "advected"; }
  int max_backtrack_substeps = 50;
  // Absorbing layer along open boundaries: momentum and elevation relax
  // toward the exterior state at rate sponge_rate_per_s * ((w - d) / w)^2
  // within distance w = sponge_width_m of an open boundary (the volume the
  // elevation relaxation removes counts as outflow). 0 width disables it.
  // With pressure = "nonhydrostatic" only the momentum (horizontal and
  // vertical) relaxes (flow/hydrostatic_step.h says why).
  double sponge_width_m = 0.0;
  double sponge_rate_per_s = 2.0;
  // Passes of the elevation solve per step (see hydrostatic_step.h): 1
  // takes the flux areas from eta^n (the paper's eta*); 2 recomputes them
  // from the mean of eta^n and eta^{n+1}, which keeps the transport of eta by
  // a strong mean flow accurate. Each pass costs one factorization.
  int surface_iterations = 1;
  // Water columns thinner than this are an error (the hull touching the
  // bottom), metres.
  double min_depth_m = 1e-3;

  // Pressure model (paper section 2.1): "hydrostatic" (q = 0, the paper's
  // results) or "nonhydrostatic": after the hydrostatic step, the
  // correction step of eq. (10) projects the velocity with the
  // hydrodynamic pressure q (flow/nonhydrostatic_correction.h). Two layers
  // keep the phase speed of linear waves within 0.71 % of
  // omega^2 = g k tanh(k h) up to k h = 5 (the vertical discretization's
  // own error, flow/layer_dispersion.h; one layer: 4.6 % at k h = pi).
  std::string pressure = "hydrostatic";
  // The correction's linear solve: conjugate gradients preconditioned by a
  // kept Cholesky factorization of an earlier step's matrix, to relative
  // residual nonhydrostatic_tolerance, at most nonhydrostatic_max_iterations;
  // the matrix is refactorized when a solve took more than
  // nonhydrostatic_refactor_iterations (the kept factor has drifted from the
  // current matrix: the surface moved, the hull's contact set changed).
  double nonhydrostatic_tolerance = 1e-10;
  // The correction under the hull (flow/nonhydrostatic_correction.h);
  // cost per triangle-step against the hydrostatic step with the same
  // layers, heaving semi-ellipsoid at 3 m/s (nonhydrostatic_benchmark):
  //  "split"      the paper's splitting: the constraint eta <= Psi is
  //               imposed in the hydrostatic step only; the correction has
  //               q = 0 on the whole surface, so where it raises a pressed
  //               column (by its flux divergence, reported per step as
  //               max_hull_surface_rise_m) the rise adds to the hull's
  //               pressure head and the next step's lambda pushes it back.
  //               The pressure matrix does not depend on the contact set:
  //               its kept factor stays a good preconditioner (5 iterations
  //               per step). 1.94x (29k triangles), 2.41x (115k), 2 layers;
  //               the rise reaches 36-41 mm at the semi-ellipsoid's blunt
  //               ends, where the hull's vertical velocity U dPsi/dx is
  //               largest.
  //  "rigid_lid"  q_N is an unknown under the pressed cells, which keeps
  //               eta = Psi there within the step; the hull pressure is
  //               lambda + q_N. The matrix changes with the contact set, so
  //               a heaving hull refactorizes it almost every step: 3.35x
  //               (29k); on 115k triangles it diverged after 31 steps (a
  //               layer emptied). Experimental.
  std::string nonhydrostatic_hull = "split";
  int nonhydrostatic_max_iterations = 200;
  int nonhydrostatic_refactor_iterations = 8;
  // With the rigid lid: refactorize before the solve when more than this
  // many cells changed contact status since the kept factorization (each
  // costs the conjugate gradients about two iterations).
  int nonhydrostatic_refactor_contact_changes = 4;
  bool nonhydrostatic() const { return pressure == "nonhydrostatic"; }

  bool IsValid(std::string* error) const;
};

}  // namespace rowflow
