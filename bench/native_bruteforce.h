#pragma once
// A native, multi-threaded, register-tiled brute-force nearest-neighbour loop
// with exactly the kernel's arithmetic (no FMA, same sum order): the yardstick
// the OpenCL brute-force kernel is measured against.
#include <cstddef>
#include <vector>

namespace fpps::bench {

struct SoaTarget {
  std::vector<float> x, y, z;  // padded to a multiple of 16 with +inf
  std::size_t blocks = 0;
};

SoaTarget toSoa(const float* xyzw, std::size_t n);
// For each of n query points (x y z w), the index and squared distance of the
// nearest target point (lowest index on ties).
void nativeNearest(const SoaTarget& t, const float* queries, std::size_t n, int* index, float* d2, int threads);

}  // namespace fpps::bench
