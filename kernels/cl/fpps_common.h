/* The arithmetic every fpps backend shares, written once in the common subset
 * of OpenCL C and C++: the OpenCL kernels include it, and so does the host
 * (src/backend), so a point is moved, a distance measured and a value
 * rounded exactly the same way on every device. This header holds the
 * dialect (qualifiers, integer types, rounding, device structure macros) and
 * the point arithmetic; each concern built on it has its own header:
 * fpps_moments.h (the sums), fpps_grid_search.h (the exact grid search),
 * fpps_normals.h (PCA normals), fpps_match_cache.h, fpps_pe_array.h. Keep
 * them to plain scalars, arrays and pointers; no vector types, no host
 * library calls. */
#ifndef FPPS_COMMON_H
#define FPPS_COMMON_H

#ifdef __OPENCL_C_VERSION__
#define FPPS_GLOBAL __global
#define FPPS_FN static inline
#if defined(__xilinx__) || defined(FPPS_FPGA)
/* v++: rint (round half to even, OpenCL's default mode) and an exact
 * conversion of the integral result, rather than relying on the saturating
 * conversion builtins; the callers' scales keep |v| < 2^63. */
#define FPPS_FIXED(v) ((long)rint(v))
#else
#define FPPS_FIXED(v) convert_long_sat_rte(v)
#endif
#define FPPS_SQRT(v) sqrt(v)
#define FPPS_ABS(v) fabs(v)
typedef long fpps_i64;
typedef uint fpps_u32;
typedef ulong fpps_u64;
#else
#define FPPS_GLOBAL
#define FPPS_FN inline
#define FPPS_FIXED(v) fpps_round_even(v)
#define FPPS_SQRT(v) std::sqrt(v)
#define FPPS_ABS(v) std::fabs(v)
typedef std::int64_t fpps_i64;
typedef std::uint32_t fpps_u32;
typedef std::uint64_t fpps_u64;
/* v rounded to the nearest integer, ties to even (what nearbyint gives in the
 * default mode and convert_long_sat_rte on devices), |v| < 2^63 (callers'
 * scales keep it so), mostly without a libm call: below 2^22 in magnitude,
 * adding and subtracting 1.5 * 2^23 rounds exactly; from 2^23 on a float is
 * an integer; between, halves need nearbyint. */
inline fpps_i64 fpps_round_even_portable(float v) {
  const float magic = 12582912.0f;
  if (v > -4194304.0f && v < 4194304.0f) return static_cast<fpps_i64>((v + magic) - magic);
  if (v > -8388608.0f && v < 8388608.0f) return static_cast<fpps_i64>(std::nearbyint(v));
  return static_cast<fpps_i64>(v);
}
/* On x86-64 one branch-free cvtss2si (the default rounding mode) does it:
 * the sums round 17 or 30 values per correspondence. */
inline fpps_i64 fpps_round_even(float v) {
#if defined(FPPS_HOST_SSE)
  return static_cast<fpps_i64>(_mm_cvtss_si64(_mm_set_ss(v)));
#else
  return fpps_round_even_portable(v);
#endif
}
#endif
#ifndef FPPS_SPAN_FN
#define FPPS_SPAN_FN FPPS_FN /* the candidate scans: the host may compile them per instruction set */
#endif

#ifdef __OPENCL_C_VERSION__
/* Kernel structure: v++ (__xilinx__, or FPPS_FPGA, which fpps's xclbin build
 * passes, should a release not define it) builds the single-work-item task
 * variant with Xilinx's HLS attributes; everywhere else they expand to
 * nothing, so PoCL and GPUs can run (and CI can test) the task variant too. */
#if defined(__xilinx__) || defined(FPPS_FPGA)
#define FPPS_XILINX 1
#endif
#if defined(FPPS_XILINX) && !defined(FPPS_TASK)
#define FPPS_TASK 1
#endif
#if defined(FPPS_XILINX)
#define FPPS_TASK_ATTR __attribute__((reqd_work_group_size(1, 1, 1)))
#define FPPS_PIPELINE __attribute__((xcl_pipeline_loop(1)))
#define FPPS_PARTITION __attribute__((xcl_array_partition(complete, 1)))
#else
#define FPPS_TASK_ATTR
#define FPPS_PIPELINE
#define FPPS_PARTITION
#endif
#ifndef FPPS_ROWS
#define FPPS_ROWS 8 /* source points per NDRange work-item */
#endif
#else
#define FPPS_PIPELINE
#define FPPS_PARTITION
#endif

/* An HLS directive where Vitis HLS synthesises this code (the C++ wrapper,
 * kernels/hls), nothing elsewhere. The small functions below say INLINE: a
 * call with a row of a fully partitioned array would otherwise make HLS
 * synthesise them as functions with array ports. */
#if defined(__SYNTHESIS__)
#define FPPS_STR(x) #x
#define FPPS_HLS(x) _Pragma(FPPS_STR(HLS x))
#else
#define FPPS_HLS(x)
#endif

#define FPPS_SLOTS 17 /* count, sum s (3), sum t (3), sum t s^T (9, row-major), sum d^2 */
#define FPPS_NO_INDEX 0x7fffffff

/* q = T p for the top three rows of T, row-major in m[12]; left-to-right sums. */
FPPS_FN void fpps_move(const float* m, const float* p, float* q) {
  FPPS_HLS(INLINE)
  q[0] = m[0] * p[0] + m[1] * p[1] + m[2] * p[2] + m[3];
  q[1] = m[4] * p[0] + m[5] * p[1] + m[6] * p[2] + m[7];
  q[2] = m[8] * p[0] + m[9] * p[1] + m[10] * p[2] + m[11];
}

/* |a - b|^2 as FLANN's L2_Simple sums it. */
FPPS_FN float fpps_distance2(const float* a, float bx, float by, float bz) {
  FPPS_HLS(INLINE)
  const float dx = a[0] - bx, dy = a[1] - by, dz = a[2] - bz;
  return dx * dx + dy * dy + dz * dz;
}

/* The bits of a non-negative float, which order as the floats do, and back. */
#ifdef __OPENCL_C_VERSION__
#define FPPS_FLOAT_BITS(v) as_uint(v)
#define FPPS_BITS_FLOAT(u) as_float(u)
#else
template <typename To, typename From>
inline To fpps_bit_cast(From v) {
  To u;
  __builtin_memcpy(&u, &v, sizeof u);
  return u;
}
#define FPPS_FLOAT_BITS(v) fpps_bit_cast<fpps_u32>(v)
#define FPPS_BITS_FLOAT(u) fpps_bit_cast<float>(u)
#endif

#endif /* FPPS_COMMON_H */
