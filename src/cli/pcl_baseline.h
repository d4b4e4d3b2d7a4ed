#pragma once
// PCL 1.13's own IterativeClosestPoint as a bench engine (built when PCL is).
#include <Eigen/Core>

#include "fpps/point_cloud.h"

namespace fpps::cli {

struct PclRun {
  double align_ms, prep_ms;  // the align call; a k-d tree build on the target, timed apart
  int iterations;
  bool converged;
  double rmse;  // sqrt(getFitnessScore(max_distance^2)): inliers only
  Eigen::Matrix4f transform;
  Eigen::Matrix4f last_step;  // getLastIncrementalTransformation()
};

bool pclAvailable();
// Paper settings: 50 iterations, 1.0 m, 1e-5 (passed explicitly). With a
// normal radius > 0, point-to-plane instead: PCL's NormalEstimation on the
// target (radius search, viewpoint at the origin; inside align_ms, as fpps
// estimates its normals inside align) and IterativeClosestPointWithNormals
// (TransformationEstimationPointToPlaneLLS).
// With gicp_neighbors > 0, Generalized-ICP instead: PCL's
// GeneralizedIterativeClosestPoint with covariances from that many
// neighbours (computed inside align, as fpps does), its step thresholds
// matched to fpps's (sqrt(epsilon) m, sqrt(2 epsilon) rad).
// `in_double`: PCL's classes with Scalar = double (its estimates, transforms
// and convergence tests in double), to tell PCL's own float rounding apart.
PclRun runPclIcp(const PointCloud& source, const PointCloud& target, const Eigen::Matrix4f& guess, int max_iterations,
                 double max_distance, double epsilon, double normal_radius = 0, bool in_double = false,
                 int gicp_neighbors = 0);

}  // namespace fpps::cli
