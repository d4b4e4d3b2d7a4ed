// The exact k-nearest search of a cloud's own points (k-nearest normals,
// GICP's covariances): fpps's beside FLANN's k-d tree and nanoflann's (when
// its header is there), on identical points, build and search timed
// together, the best of a few runs. Prints a table; no assertions.
//   fpps_knn_bench [SCAN.bin|.pcd ...]   (default: a synthetic street scan)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <flann/flann.hpp>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "cloud/k_nearest.h"
#include "fpps/io.h"
#include "fpps/local_map.h"
#include "fpps/synthetic.h"
#if __has_include(<nanoflann.hpp>)
#include <nanoflann.hpp>
#define FPPS_HAVE_NANOFLANN 1
#endif

using namespace fpps;

namespace {

using Rows = std::vector<float>;  // k squared distances a query
using Search = std::function<Rows(const PointCloud&, int k, int threads)>;

Rows ownSearch(const PointCloud& c, int k, int threads) {
  std::vector<std::uint32_t> all(c.size()), index;
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = std::uint32_t(i);
  Rows d2;
  KNearestSearch(c, k).search(all, threads, index, d2);
  return d2;
}

Rows flannSearch(const PointCloud& c, int k, int threads) {
  flann::Index<flann::L2_Simple<float>> index(
      flann::Matrix<float>(const_cast<float*>(c.data()), c.size(), 3, 4 * sizeof(float)),
      flann::KDTreeSingleIndexParams(15));
  index.buildIndex();
  std::vector<std::size_t> found(c.size() * std::size_t(k));
  Rows d2(found.size());
  flann::Matrix<std::size_t> rows(found.data(), c.size(), std::size_t(k));
  flann::Matrix<float> dist(d2.data(), c.size(), std::size_t(k));
  flann::SearchParams exact(flann::FLANN_CHECKS_UNLIMITED, 0.0f, true);
  exact.cores = threads;
  index.knnSearch(flann::Matrix<float>(const_cast<float*>(c.data()), c.size(), 3, 4 * sizeof(float)), rows, dist,
                  std::size_t(k), exact);
  return d2;
}

#ifdef FPPS_HAVE_NANOFLANN
struct CloudAdaptor {
  const PointCloud& c;
  std::size_t kdtree_get_point_count() const { return c.size(); }
  float kdtree_get_pt(std::size_t i, std::size_t a) const { return c.data()[4 * i + a]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

Rows nanoflannSearch(const PointCloud& c, int k, int threads) {
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudAdaptor>, CloudAdaptor, 3,
                                                   std::uint32_t>;
  const CloudAdaptor adaptor{c};
  const Tree tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  Rows d2(c.size() * std::size_t(k));
  const long n = long(c.size());
#pragma omp parallel for schedule(dynamic, 256) num_threads(threads)
  for (long i = 0; i < n; ++i) {
    std::uint32_t found[1024];
    tree.knnSearch(c.data() + 4 * i, std::size_t(k), found, d2.data() + std::size_t(i) * std::size_t(k));
  }
  return d2;
}
#endif

double bestMs(const Search& search, const PointCloud& c, int k, int threads, Rows& out) {
  double best = 1e300;
  for (int run = 0; run < 5; ++run) {
    const auto start = std::chrono::steady_clock::now();
    out = search(c, k, threads);
    best = std::min(best, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  }
  return best;
}

PointCloud voxels(const PointCloud& c, double size, std::size_t per_voxel) {
  LocalMapOptions o;
  o.voxel_size = size, o.points_per_voxel = per_voxel, o.radius = 1e9;
  LocalMap map(o);
  map.update(c, Eigen::Vector3d::Zero());
  return map.points();
}

std::string cpuName() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::pair<std::string, PointCloud>> scans;
  for (int a = 1; a < argc; ++a) {
    const std::string path = argv[a];
    const std::size_t cut = path.rfind("sequences/");  // a sequence's scan: from its number on
    scans.push_back({cut == std::string::npos ? path : path.substr(cut + 10), readCloud(path)});
  }
  if (scans.empty()) scans.push_back({"synthetic street scan", sampleStreetScene(120000, 7, 1)});
  std::vector<std::pair<std::string, Search>> engines{{"fpps", ownSearch}, {"FLANN", flannSearch}};
#ifdef FPPS_HAVE_NANOFLANN
  engines.push_back({"nanoflann", nanoflannSearch});
#endif
  std::printf("machine: %s, %u hardware threads; build and search of every point's k nearest, best of 5\n\n",
              cpuName().c_str(), std::thread::hardware_concurrency());
  std::printf("| cloud | points | k | threads |");
  for (const auto& engine : engines) std::printf(" %s ms |", engine.first.c_str());
  for (std::size_t e = 1; e < engines.size(); ++e) std::printf(" %s / fpps |", engines[e].first.c_str());
  std::printf(" same distances |\n|---|---|---|---|");
  for (std::size_t e = 1; e < 2 * engines.size(); ++e) std::printf("---|");
  std::printf("---|\n");
  for (const auto& [name, scan] : scans)
    for (const auto& [kind, cloud] :
         std::vector<std::pair<std::string, PointCloud>>{{"whole scan", scan},
                                                         {"0.25 m voxels", voxels(scan, 0.25, 1)},
                                                         {"map, 0.3 m voxels of 2", voxels(scan, 0.3, 2)}})
      for (int k : {10, 20})
        for (int threads : {1, 2}) {
          std::vector<double> ms;
          bool same = true;
          Rows ref, rows;
          for (const auto& [engine, search] : engines) {
            ms.push_back(bestMs(search, cloud, k, threads, ms.empty() ? ref : rows));
            same = same && (ms.size() == 1 || rows == ref);
          }
          std::printf("| %s, %s | %zu | %d | %d |", name.c_str(), kind.c_str(), cloud.size(), k, threads);
          for (double t : ms) std::printf(" %.2f |", t);
          for (std::size_t e = 1; e < ms.size(); ++e) std::printf(" %.2fx |", ms[e] / ms[0]);
          std::printf(" %s |\n", same ? "yes" : "NO");
        }
  return 0;
}
