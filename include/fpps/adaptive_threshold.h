#pragma once
// The adaptive correspondence threshold of KISS-ICP (Vizzo et al. 2023,
// eq. 5-6): sigma is the RMS of the motion model's deviation (how far the
// constant-velocity prediction was from the registered pose, its rotation
// measured at the sensor's range), over frames that moved at all; the
// registration then takes 3 sigma as its maximum correspondence distance.
// KISS-ICP measures the rotation at the sensor's nominal max range (100 m);
// with max_range 0 it is measured at each frame's own reach instead (the
// range given to update(): odometry passes the scan's 95th percentile, or its
// median for the coarse stage's windowed one), so
// a handheld 70-degree sensor indoors is not judged as a car's 360-degree one.
#include <cstddef>
#include <deque>

#include "fpps/sequence.h"

namespace fpps {

// KISS-ICP's defaults: the sigma before any motion (m) and the least motion
// a frame must show to count (m); the class's and odometry's.
constexpr double kAdaptiveInitialSigma = 2.0, kAdaptiveMinMotion = 0.1;

class AdaptiveThreshold {
 public:
  // `window` > 0: the RMS over the latest `window` samples only (the
  // prediction's error as it is now); 0: over all, as KISS-ICP.
  AdaptiveThreshold(double initial_sigma = kAdaptiveInitialSigma, double min_motion = kAdaptiveMinMotion,
                    double max_range = 100.0, std::size_t window = 0);
  // The deviation of one frame: prediction^-1 * registered pose; `range`
  // (m, > 0) is the lever arm for its rotation where max_range is 0.
  void update(const Pose& model_deviation, double range = 0);
  double sigma() const;
  std::size_t samples() const { return samples_; }

 private:
  double initial_, min_motion_, max_range_;
  std::size_t window_;
  double sse_ = 0;
  std::size_t samples_ = 0;
  std::deque<double> latest_;  // the window's squared errors
};

}  // namespace fpps
