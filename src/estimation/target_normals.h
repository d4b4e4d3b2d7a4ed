#pragma once
// Point-to-plane's target normals, however they come: the user's (one per
// given point), estimated by the backend for its own fused pass, or on
// demand on the host where the host adapter's correspondences need them
// (radius normals on the target model's grid where it serves, or the k
// nearest points': the same bits as a backend's, point by point).
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "fpps/backend.h"
#include "fpps/finite_cloud.h"
#include "fpps/normals.h"

namespace fpps {

class TargetNormals {
 public:
  // One per point of the cloud given as target (zero or NaN: none).
  void setGiven(std::vector<Eigen::Vector3f> normals);
  void invalidate() { dirty_ = true; }  // a new target, or new options
  bool dirty() const { return dirty_; }
  // Computes what is computed up front and puts into `model` what a
  // backend's fused pass needs; options.threads: the host's.
  void prepare(const FiniteCloud& target, const NormalOptions& options, TargetModel& model);
  // The normals (4 floats a finite target point), known at least at the
  // matches' target points: those not yet known are computed now (on
  // `model`'s grid where it is the one they need).
  const float* at(const Correspondences& matches, const TargetModel& model);
  // The normals known so far (on demand: those computed yet; else those
  // `backend` estimated for its pass).
  const Normals& known(Backend& backend);

 private:
  // Ones the host holds whole: the user's.
  bool whole() const { return !given_.empty(); }
  void startField(const TargetModel& model);

  const PointCloud* cloud_ = nullptr;  // the target's finite points
  NormalOptions options_;
  std::vector<Eigen::Vector3f> given_;
  Normals normals_;                     // the user's, or read back from the backend
  std::unique_ptr<NormalField> field_;  // on demand
  std::unique_ptr<NormalField> spare_;  // the last target's, for its memory
  bool dirty_ = true;
};

// A field's values at the matches' target points (each computed once).
void requireAt(NormalField& field, const Correspondences& matches);

}  // namespace fpps
