#include <cstring>

#include "fpps/io.h"

namespace fpps {

PointCloud parseKittiBin(const std::string& bytes, const std::string& name) {
  constexpr std::size_t kRecord = 4 * sizeof(float);  // x y z reflectance
  if (bytes.size() % kRecord != 0)
    throw IoError(name + ": KITTI .bin size " + std::to_string(bytes.size()) +
                  " is not a multiple of 16 bytes (truncated or not a KITTI scan)");
  const std::size_t n = bytes.size() / kRecord;
  PointCloud cloud;
  cloud.reserve(n);
  float rec[4];
  for (std::size_t i = 0; i < n; ++i) {
    std::memcpy(rec, bytes.data() + i * kRecord, kRecord);
    cloud.push_back(rec[0], rec[1], rec[2]);
  }
  return cloud;
}

}  // namespace fpps
