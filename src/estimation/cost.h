#pragma once
// A cost of ICP as one object (small_gicp's factor, kept fusable on a
// device): what it asks of the target model, how one iteration's
// correspondences (or a fused pass's sums) become an increment, and the
// covariance of a solution. Each cost owns its state (GICP's covariances);
// target normals are the target's, shared by the costs that need them and
// settable by the user. IterativeClosestPoint runs the loop and knows no cost
// by name: it asks makeCost (cost_registry.cpp) for the one a method names.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>

#include "estimation/target_normals.h"
#include "fpps/backend.h"
#include "fpps/covariance.h"
#include "fpps/finite_cloud.h"
#include "fpps/gicp.h"
#include "fpps/method.h"
#include "fpps/normals.h"
#include "fpps/plane_system.h"
#include "fpps/target_model.h"

namespace fpps {

// What the costs read of the ICP's settings.
struct CostSettings {
  NormalOptions normals;  // the host's normal estimation (its threads: the host's)
  double huber = 0;       // point-to-plane's Huber threshold (0: none)
  GicpOptions gicp;
  // An inner optimiser stops at a step with |dt|^2 <= this and cos(angle) >= step_cosine.
  double step_translation = 0, step_cosine = 1;
};

// What a cost works on, for one call.
struct CostInputs {
  Backend& backend;
  const FiniteCloud& source;
  const FiniteCloud& target;
  const TargetModel& model;
  TargetNormals& target_normals;
  const CostSettings& settings;
  int threads() const { return settings.normals.threads; }
};

// One iteration's increment from the correspondences at T.
struct CostStep {
  std::uint64_t correspondences = 0;
  Eigen::Matrix4d increment = Eigen::Matrix4d::Identity();
  bool degenerate = false;
  double mse = 0;                                          // of the correspondences, before the update
  std::optional<Conditioning> conditioning;                // where the cost measures it
  static CostStep tooFew(std::uint64_t correspondences) {  // fewer than the 3 a motion needs
    CostStep s;
    s.correspondences = correspondences;
    return s;
  }
};

class Cost {
 public:
  virtual ~Cost() = default;
  // The pass it asks a backend to fuse (Moments: none beyond point-to-point's).
  virtual FusedCost fusedPass() const = 0;
  // A new source or target: drop what was computed from the old one.
  virtual void sourceChanged() {}
  virtual void targetChanged() {}
  // Before the passes (timed as normals): what it needs of each cloud. True
  // where it changed what the model carries (the backend gets it again).
  virtual bool prepare(const CostInputs& in, TargetModel& model) = 0;
  // One iteration at T; `searched` is called when the backend's part is done.
  virtual CostStep step(const CostInputs& in, const Eigen::Matrix4d& T, double max_squared_distance,
                        const std::function<void()>& searched) = 0;
  // The covariance of the solution T from its own system (covariance.h).
  virtual EstimateCovariance covariance(const CostInputs& in, const Eigen::Matrix4d& T,
                                        double max_squared_distance) = 0;
};

// The cost a method names (cost_registry.cpp).
std::unique_ptr<Cost> makeCost(Method method);

}  // namespace fpps
