// Linear dispersion of the non-hydrostatic correction's vertical
// discretization (flow/nonhydrostatic_correction.h), exact in the
// horizontal and in time: for a wave e^{i(kx - omega t)} over a flat bottom
// of depth h on N equal layers, the semi-discrete omega^2 against the exact
// omega^2 = g k tanh(k h). The vertical part of the scheme's phase error,
// which the dispersion verification measures and the options' documentation
// quotes (flow/flow_options.h).
#pragma once

namespace rowflow {

// Phase speed of the compact N-layer scheme over the exact one,
// c_N / c = omega_N / omega, at dimensionless wavenumber kh > 0, layers >= 1.
// The hydrostatic model's counterpart is sqrt(kh / tanh(kh)).
double CompactLayersPhaseSpeedRatio(double kh, int layers);

}  // namespace rowflow
