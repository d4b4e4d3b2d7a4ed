#pragma once
// fpps bench --profile: where a frame's time goes, phase by phase, and what
// the searches did, summed over a sequence's pairs and reported per frame.
#include <nlohmann/json.hpp>
#include <string>

#include "fpps/align_profile.h"

namespace fpps::cli {

class ProfileSums {
 public:
  // One frame: its latency, the setInput* calls' share and align()'s profile.
  void add(double frame_ms, double input_ms, const AlignProfile& p);
  bool empty() const { return frames_ == 0; }
  static std::string markdownHeader();
  std::string markdownRow(const std::string& sequence, const std::string& engine) const;
  nlohmann::json json() const;

 private:
  double perFrame(double sum) const { return sum / double(frames_); }
  double restMs() const;  // the frame's time no phase accounts for
  int frames_ = 0;
  double frame_ms_ = 0, input_ms_ = 0;
  AlignProfile sum_;  // phases, iterations and counts summed over frames
};

}  // namespace fpps::cli
