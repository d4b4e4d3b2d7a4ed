#pragma once
// ICP's settings and their defaults, written once. The defaults are the
// paper's protocol (1.0 m, at most 50 iterations, transformation epsilon
// 1e-5, point-to-point): the command line and Python start from them.
// IterativeClosestPoint and the PCL drop-in start from pcl(), PCL 1.13's
// own defaults, so that code moved over from PCL behaves as it did.
#include <cfloat>
#include <cstddef>

#include "fpps/gicp.h"
#include "fpps/method.h"
#include "fpps/normals.h"

namespace fpps {

// The paper's protocol samples this many source points a frame: the default
// of odometry, localization, the bench and the demo alike.
constexpr std::size_t kPaperSample = 4096;

// Anderson acceleration remembers at most this many steps.
constexpr int kMaxAndersonHistory = 16;

struct IcpSettings {
  double max_correspondence_distance = 1.0;  // m; farther correspondences are rejected
  int max_iterations = 50;
  double transformation_epsilon = 1e-5;         // converged when |dt|^2 <= this (and the rotation test)
  double rotation_epsilon = 0;                  // a cosine; 0: 1 - transformation_epsilon, as PCL 1.13
  double euclidean_fitness_epsilon = -DBL_MAX;  // relative MSE change to stop at (-DBL_MAX: off)
  // Stop where two increments in a row undo each other (convergence.h's
  // alternation; off: PCL's iterations to max_iterations).
  bool stop_alternating = false;
  Method method = Method::PointToPoint;
  NormalOptions normals;  // point-to-plane: how target normals are estimated
  double huber = 0;       // point-to-plane: Huber threshold on residuals (m; 0: plain least squares)
  int anderson = 0;       // Anderson acceleration over this many steps (0: off, PCL's iterations)
  GicpOptions gicp;       // Generalized-ICP: the points' covariances and its optimiser

  // PCL 1.13's IterativeClosestPoint: no distance limit (sqrt(DBL_MAX)),
  // 10 iterations, epsilon 0.
  static IcpSettings pcl();
  // LiDAR odometry's and localization's measured best: the paper's with
  // point-to-plane, stopping where the pose alternates (docs/odometry.md).
  static IcpSettings odometry();
  // PCL 1.13's GeneralizedIterativeClosestPoint: 5 m, 200 iterations,
  // steps of 5e-4 m and 2e-3 rad to converge at, 20 inner steps.
  static IcpSettings pclGicp();
};

}  // namespace fpps
