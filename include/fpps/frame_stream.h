#pragma once
// A frame stream: scans handed to the tool one after another over a pipe (or
// in a file) by a front end that reads what the C++ readers do not, such as
// ROS bags and MCAP (the Python package's `fpps` command). Little-endian:
//   header  "FPPSFS01", uint64 frame count, uint32 name length, the name's bytes
//   frame   int64 stamp (ns), uint64 points N, uint32 flags (1: times follow), uint32 0,
//           N x 3 float32 x y z, then with flag 1 N float32 capture times (s, any origin)
// The Python writer is python/fpps/frame_stream.py.
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "fpps/point_cloud.h"
#include "fpps/sequence.h"

namespace fpps {

class FrameStreamReader {
 public:
  // Reads the header from `in` (not owned, left open); IoError naming
  // `name` when it is not a frame stream.
  FrameStreamReader(std::FILE* in, std::string name);
  std::size_t frameCount() const { return count_; }
  const std::string& sequenceName() const { return sequence_name_; }
  std::size_t framesRead() const { return read_; }
  // The next frame; IoError when the stream ends early or is malformed.
  StampedScan next();

 private:
  void readExactly(void* out, std::size_t bytes, const char* what);
  std::vector<float> readFloats(std::size_t count, const char* what);
  std::FILE* in_;
  std::string name_, sequence_name_;
  std::size_t count_ = 0, read_ = 0;
};

// A Sequence over a frame stream: its scans are read in frame order, each
// once (a frame range skips the frames before it); times are the stamps (s).
Sequence readFrameStream(std::FILE* in, const std::string& name);

}  // namespace fpps
