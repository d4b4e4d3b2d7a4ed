#pragma once
// A drop-in for PCL programs: fpps::pcl::IterativeClosestPoint<PointSource,
// PointTarget> takes pcl::PointCloud<PointT>::ConstPtr and offers PCL 1.13's
// setters, align(output[, guess]), getFinalTransformation(), hasConverged()
// and getFitnessScore(), with the same semantics (fpps/icp.h lists the
// deliberate differences). Switching a program is one include and one type:
//
//   #include <fpps/pcl.h>                                      // was <pcl/registration/icp.h>
//   fpps::pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;  // was pcl::...
//
// Any point type with x, y, z works. The backend is FPPS_BACKEND's, else
// "cpu"; a constructor takes a name. Header-only over the fpps library: the
// program links PCL itself, as before, and fpps::fpps.
#include <pcl/common/transforms.h>
#include <pcl/point_cloud.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>

#include "fpps/icp.h"

namespace fpps::pcl {

namespace detail {
// x y z of every point, read with the point type's own stride (PCL keeps
// x y z contiguous, in its 16-byte-aligned data[4]).
template <typename PointT>
PointCloud toCloud(const ::pcl::PointCloud<PointT>& cloud) {
  static_assert(sizeof(PointT) % sizeof(float) == 0, "point type size must be a multiple of a float");
  if (cloud.empty()) return PointCloud();
  return PointCloud::fromBuffer(&cloud.points[0].x, cloud.size(), sizeof(PointT) / sizeof(float));
}

template <typename PointT>
std::vector<Eigen::Vector3f> normalsOf(const ::pcl::PointCloud<PointT>& cloud) {
  std::vector<Eigen::Vector3f> n;
  n.reserve(cloud.size());
  for (const PointT& p : cloud.points) n.emplace_back(p.normal_x, p.normal_y, p.normal_z);
  return n;
}
}  // namespace detail

template <typename PointSource, typename PointTarget, typename Scalar = float>
class IterativeClosestPoint {
  static_assert(std::is_same<Scalar, float>::value, "fpps computes in float, as PCL's default Scalar");

 public:
  using PointCloudSource = ::pcl::PointCloud<PointSource>;
  using PointCloudSourcePtr = typename PointCloudSource::Ptr;
  using PointCloudSourceConstPtr = typename PointCloudSource::ConstPtr;
  using PointCloudTarget = ::pcl::PointCloud<PointTarget>;
  using PointCloudTargetPtr = typename PointCloudTarget::Ptr;
  using PointCloudTargetConstPtr = typename PointCloudTarget::ConstPtr;
  using Matrix4 = Eigen::Matrix<Scalar, 4, 4>;
  using Ptr = std::shared_ptr<IterativeClosestPoint>;
  using ConstPtr = std::shared_ptr<const IterativeClosestPoint>;

  IterativeClosestPoint() : IterativeClosestPoint(defaultBackendName()) {}
  explicit IterativeClosestPoint(const std::string& backend, const BackendOptions& options = {})
      : icp_(backend, options) {}
  virtual ~IterativeClosestPoint() = default;

  void setInputSource(const PointCloudSourceConstPtr& cloud) {
    source_ = cloud;
    icp_.setInputSource(detail::toCloud(*cloud));
  }
  void setInputTarget(const PointCloudTargetConstPtr& cloud) {
    target_ = cloud;
    icp_.setInputTarget(detail::toCloud(*cloud));
  }
  PointCloudSourceConstPtr const getInputSource() { return source_; }
  PointCloudTargetConstPtr const getInputTarget() { return target_; }

  void setMaxCorrespondenceDistance(double d) { icp_.setMaxCorrespondenceDistance(d); }
  double getMaxCorrespondenceDistance() const { return icp_.getMaxCorrespondenceDistance(); }
  void setMaximumIterations(int n) { icp_.setMaximumIterations(n); }
  int getMaximumIterations() const { return icp_.getMaximumIterations(); }
  void setTransformationEpsilon(double e) { icp_.setTransformationEpsilon(e); }
  double getTransformationEpsilon() const { return icp_.getTransformationEpsilon(); }
  void setTransformationRotationEpsilon(double c) { icp_.setTransformationRotationEpsilon(c); }
  double getTransformationRotationEpsilon() const { return icp_.getSettings().rotation_epsilon; }
  void setEuclideanFitnessEpsilon(double e) { icp_.setEuclideanFitnessEpsilon(e); }
  double getEuclideanFitnessEpsilon() const { return icp_.getSettings().euclidean_fitness_epsilon; }

  // As PCL: `output` is the source moved by the final transform (all fields kept).
  void align(PointCloudSource& output) { align(output, Matrix4::Identity()); }
  void align(PointCloudSource& output, const Matrix4& guess) {
    if (!source_) throw std::invalid_argument("fpps: no source cloud set");
    icp_.setTransformationMatrix(guess);
    const Eigen::Matrix4f T = icp_.align();
    ::pcl::transformPointCloud(*source_, output, T);
  }

  Matrix4 getFinalTransformation() const { return icp_.getFinalTransformation(); }
  Matrix4 getLastIncrementalTransformation() const { return icp_.getLastIncrementalTransformation(); }
  bool hasConverged() const { return icp_.hasConverged(); }
  double getFitnessScore(double max_range = std::numeric_limits<double>::max()) {
    return icp_.getFitnessScore(max_range);
  }

  // fpps's own: why it stopped, how many iterations, and the engine itself.
  StopReason getStopReason() const { return icp_.getStopReason(); }
  int getIterations() const { return icp_.getIterations(); }
  fpps::IterativeClosestPoint& engine() { return icp_; }

 protected:
  fpps::IterativeClosestPoint icp_;
  PointCloudSourceConstPtr source_;
  PointCloudTargetConstPtr target_;
};

// Point-to-plane (PCL's IterativeClosestPointWithNormals with its default
// point-to-plane LLS): the target's normal_x/y/z fields are its normals
// (NaN or zero: none, that point is not matched).
template <typename PointSource, typename PointTarget = PointSource, typename Scalar = float>
class IterativeClosestPointWithNormals : public IterativeClosestPoint<PointSource, PointTarget, Scalar> {
  using Base = IterativeClosestPoint<PointSource, PointTarget, Scalar>;

 public:
  using typename Base::PointCloudTargetConstPtr;

  IterativeClosestPointWithNormals() : IterativeClosestPointWithNormals(defaultBackendName()) {}
  explicit IterativeClosestPointWithNormals(const std::string& backend, const BackendOptions& options = {})
      : Base(backend, options) {
    this->icp_.setMethod(Method::PointToPlane);
  }
  void setInputTarget(const PointCloudTargetConstPtr& cloud) {
    Base::setInputTarget(cloud);
    this->icp_.setTargetNormals(detail::normalsOf(*cloud));
  }
};

// Generalized-ICP (PCL's GeneralizedIterativeClosestPoint): each point's
// covariance from its k nearest neighbours, plane-to-plane residuals. Starts
// from PCL 1.13's defaults (IcpSettings::pclGicp()); the solution is PCL's
// (the same minimum), reached by Gauss-Newton instead of PCL's BFGS.
template <typename PointSource, typename PointTarget = PointSource, typename Scalar = float>
class GeneralizedIterativeClosestPoint : public IterativeClosestPoint<PointSource, PointTarget, Scalar> {
  using Base = IterativeClosestPoint<PointSource, PointTarget, Scalar>;

 public:
  GeneralizedIterativeClosestPoint() : GeneralizedIterativeClosestPoint(defaultBackendName()) {}
  explicit GeneralizedIterativeClosestPoint(const std::string& backend, const BackendOptions& options = {})
      : Base(backend, options) {
    this->icp_.setSettings(IcpSettings::pclGicp());
  }
  // Neighbours per point covariance (PCL's k_correspondences_, default 20).
  void setCorrespondenceRandomness(int k) {
    setGicp([&](GicpOptions& o) { o.neighbors = k; });
  }
  int getCorrespondenceRandomness() const { return this->icp_.getGicpOptions().neighbors; }
  // Optimiser steps per correspondence search (default 20).
  void setMaximumOptimizerIterations(int n) {
    setGicp([&](GicpOptions& o) { o.optimizer_iterations = n; });
  }
  int getMaximumOptimizerIterations() const { return this->icp_.getGicpOptions().optimizer_iterations; }
  // PCL's rotation epsilon: the largest change of a rotation entry (about
  // the angle, rad) still counted as converged (default 2e-3).
  void setRotationEpsilon(double epsilon) {
    if (!(epsilon > 0)) throw std::invalid_argument("fpps: GICP rotation epsilon must be > 0");
    this->icp_.setTransformationRotationEpsilon(std::cos(std::min(epsilon, 1.0)));
  }
  double getRotationEpsilon() const { return std::acos(this->icp_.getSettings().rotation_epsilon); }
  // PCL's transformation epsilon here bounds the translation's change (m, default 5e-4).
  void setTransformationEpsilon(double epsilon) {
    if (!(epsilon >= 0)) throw std::invalid_argument("fpps: transformation epsilon must be >= 0");
    this->icp_.setTransformationEpsilon(epsilon * epsilon);
  }
  double getTransformationEpsilon() const { return std::sqrt(this->icp_.getTransformationEpsilon()); }

 private:
  template <typename Change>
  void setGicp(Change change) {
    GicpOptions o = this->icp_.getGicpOptions();
    change(o);
    this->icp_.setGicpOptions(o);
  }
};

}  // namespace fpps::pcl
