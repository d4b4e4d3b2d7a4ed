#include "bench_pairs.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "fpps/io.h"
#include "fpps/sampling.h"

namespace fpps::cli {
namespace {

bool inDenseBox(const Eigen::Vector3f& p) {
  return std::abs(p.x()) <= 20 && std::abs(p.y()) <= 30 && p.z() >= -3 && p.z() <= 9;
}

// The points of `cloud` moved by T that fall in the dense box, appended to out.
void addCropped(const PointCloud& cloud, const Eigen::Matrix4f& T, PointCloud& out) {
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f p = T.topLeftCorner<3, 3>() * cloud.point(i) + T.topRightCorner<3, 1>();
    if (inDenseBox(p)) out.push_back(p);
  }
}

}  // namespace

BenchPair benchPair(const Sequence& seq, std::size_t i, const PairOptions& o) {
  const PointCloud next = finitePoints(readCloud(seq.scans[i + 1]));
  if (!o.dense) return {readCloud(seq.scans[i]), o.full ? next : randomSample(next, o.sample, i + 1)};
  if (!seq.ground_truth)
    throw std::invalid_argument("fpps: bench --dense merges scans by their ground-truth poses; sequence " + seq.name +
                                " has none");
  if (i + 1 < kDenseScans)
    throw std::invalid_argument("fpps: bench --dense needs " + std::to_string(kDenseScans - 1) +
                                " scans before frame " + std::to_string(i));
  BenchPair pair;
  for (std::size_t k = i + 1 - kDenseScans; k <= i; ++k)
    addCropped(finitePoints(readCloud(seq.scans[k])), seq.groundTruthMotion(i, k).cast<float>(), pair.target);
  addCropped(next, Eigen::Matrix4f::Identity(), pair.source);
  return pair;
}

void savePair(const std::string& dir, const std::string& sequence, std::size_t i, const BenchPair& pair) {
  const std::filesystem::path folder = std::filesystem::path(dir) / sequence;
  std::filesystem::create_directories(folder);
  char name[32];
  std::snprintf(name, sizeof name, "%06zu", i);
  writeCloud((folder / (std::string(name) + "_target.bin")).string(), pair.target);
  writeCloud((folder / (std::string(name) + "_source.bin")).string(), pair.source);
}

}  // namespace fpps::cli
