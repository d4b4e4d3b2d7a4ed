/* Target normals for point-to-plane ICP: each target point's PCA normal from
 * its neighbours within the radius, on the normal grid (fpps_point_normal:
 * the host's NormalField runs the same arithmetic in the same order).
 *   default     NDRange: one sorted target point per work-item.
 *   FPPS_TASK   single-work-item task: one loop over all points.
 * normals: 4 floats per point, by original index (w = 0: none). */
#pragma OPENCL FP_CONTRACT OFF
#include "fpps_normals.h"

/* params: squared radius, fewest neighbours; viewpoint: xyz. */
__kernel FPPS_TASK_ATTR void estimate_normals(uint n_points, FPPS_GRID_PARAMS, float2 params, float4 viewpoint,
                                              __global float* restrict normals) {
  const fpps_grid g = FPPS_GRID_FROM_PARAMS;
  const float view[3] = {viewpoint.x, viewpoint.y, viewpoint.z};
#ifdef FPPS_TASK
  for (uint j = 0; j < n_points; ++j) {
#else
  const uint j = get_global_id(0);
  if (j < n_points) {
#endif
    const float p[3] = {tx[j], ty[j], tz[j]};
    float n[4];
    fpps_point_normal(p, &g, reach, params.x, (int)params.y, view, n);
    for (int a = 0; a < 4; ++a) normals[4 * original[j] + a] = n[a];
  }
}
