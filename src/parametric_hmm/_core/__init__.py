"""The numerical core: duration-HMM kernels, Gaussian densities, the fused pass, JIT, BLAS.

Pure functions on plain arrays that know nothing of settings or models
(docs/design.md §2.1). Private: the models above are the public API.
"""
