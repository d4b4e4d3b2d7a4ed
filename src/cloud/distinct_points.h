#pragma once
// The distinct positions of a cloud (by their bits), each under its lowest
// index: a search over them finds what a search over the whole cloud finds
// with ties to the lowest index, without scanning stacks of repeats.
#include <cstddef>
#include <vector>

#include "fpps/point_cloud.h"

namespace fpps {

// The first index of each distinct position, increasing; empty when every
// point is distinct (the usual case).
std::vector<std::size_t> firstOfEachPosition(const PointCloud& cloud);

}  // namespace fpps
