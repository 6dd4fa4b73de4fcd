"""Physics core of tvc-gym: batched numba kernels; never imports gymnasium, torch or SB3."""
