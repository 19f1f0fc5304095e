# Benchmarks (not tests): added as they are written.
