#pragma once
// The grid normal estimation searches (cells of the radius), shared by
// the host's NormalField and the OpenCL normals kernel: the neighbours' sums
// follow its order, so both give the same normals.
#include "cloud/target_grid.h"
#include "fpps/normals.h"

namespace fpps {

constexpr int kNormalGridReach = 1;
TargetGrid buildNormalGrid(const PointCloud& cloud, const NormalOptions& options);

}  // namespace fpps
