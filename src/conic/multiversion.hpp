// Function multiversioning for the hot kernels of hoclbf::conic: each marked function is compiled
// twice, for AVX2 and for the baseline, and the dynamic loader picks one at
// start-up (GNU ifunc). The library stays baseline-compatible — no -march flag reaches Eigen or
// the public headers, so object layouts and alignment match the caller's — while the dense
// kernels get 4-wide vectors where the CPU has them (docs/performance.md).
#pragma once

// With HOCLBF_AVX2 (CMakeLists.txt) the whole layer is compiled for AVX2 and needs no clones.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && \
    !defined(__AVX2__)
#define HOCLBF_CONIC_MULTIVERSION __attribute__((target_clones("avx2", "default")))
#else
#define HOCLBF_CONIC_MULTIVERSION
#endif
