#pragma once
// voxelDownsample in contiguous parts, each on whichever thread is free, and
// joined into the very cloud one pass gives: a part's first point of a voxel
// is the cloud's where no earlier part holds that voxel.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "fpps/point_cloud.h"
#include "map/voxel_index.h"

namespace fpps {

struct VoxelPart {
  PointCloud points;                // the first point of each voxel met in the part, in input order
  std::vector<std::uint64_t> keys;  // their voxels
  VoxelIndex seen;                  // the same voxels, to look up
};

// The part [from, to) of `cloud` filtered at voxels of `size`, into `part`
// (in its memory: a part kept from scan to scan allocates nothing).
void filterPart(const PointCloud& cloud, std::size_t from, std::size_t to, double size, VoxelPart& part);

// The parts, in input order, joined (voxelDownsample(cloud, size)); the
// first part's points are moved out.
PointCloud joinVoxelParts(std::vector<VoxelPart>& parts);

}  // namespace fpps
