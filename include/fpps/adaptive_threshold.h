#pragma once
// The adaptive correspondence threshold of KISS-ICP (Vizzo et al. 2023,
// eq. 5-6): sigma is the RMS of the motion model's deviation (how far the
// constant-velocity prediction was from the registered pose, its rotation
// measured at the sensor's range), over frames that moved at all; the
// registration then takes 3 sigma as its maximum correspondence distance.
#include "fpps/sequence.h"

namespace fpps {

class AdaptiveThreshold {
 public:
  AdaptiveThreshold(double initial_sigma = 2.0, double min_motion = 0.1, double max_range = 100.0);
  // The deviation of one frame: prediction^-1 * registered pose.
  void update(const Pose& model_deviation);
  double sigma() const;
  std::size_t samples() const { return samples_; }

 private:
  double initial_, min_motion_, max_range_;
  double sse_ = 0;
  std::size_t samples_ = 0;
};

}  // namespace fpps
