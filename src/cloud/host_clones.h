#pragma once
// FPPS_HOST_CLONES: a host function compiled twice (AVX2 where the CPU has
// it, else the baseline), chosen once at load time. The clones run the same
// IEEE operations lane by lane (contraction is off), so the same bits either
// way; FPPS_NO_CLONES builds the baseline only (tools/compare-builds.sh).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SYNTHESIS__) && \
    !defined(FPPS_NO_CLONES)
#define FPPS_HOST_CLONES_ON 1
#define FPPS_HOST_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define FPPS_HOST_CLONES
#endif
