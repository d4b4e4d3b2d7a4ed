#pragma once
// The clouds fpps bench registers for frames (i, i+1) of a sequence, built
// one way for every engine (and saved for peers that run outside it).
#include <cstddef>
#include <string>

#include "fpps/icp_settings.h"
#include "fpps/point_cloud.h"
#include "fpps/sequence.h"

namespace fpps::cli {

struct PairOptions {
  bool full = false;                  // the whole source scan, not a sample
  std::size_t sample = kPaperSample;  // source points otherwise
  bool dense = false;                 // the dense case (benchPair)
};

// The dense case merges this many scans into each target.
constexpr std::size_t kDenseScans = 3;

// Dense case: the target is scans i-2..i merged into scan i's frame by the
// ground-truth poses and the source the whole scan i+1, both cropped to the
// box around the sensor where a scan is densest (x within 20 m, y within
// 30 m, z from -3 to 9 m: 40 x 60 x 12 m, as the dense outdoor
// pair). The first pair it can build is therefore frame kDenseScans - 1.
struct BenchPair {
  PointCloud target, source;
};
BenchPair benchPair(const Sequence& seq, std::size_t i, const PairOptions& o);

// Writes the pair as DIR/SEQ/NNNNNN_target.bin and _source.bin (KITTI .bin).
void savePair(const std::string& dir, const std::string& sequence, std::size_t i, const BenchPair& pair);

}  // namespace fpps::cli
