#pragma once
// What a target needs, built once and handed whole to a backend
// (Backend::setTarget): its points, the exact search's grid for the maximum
// correspondence distance, and the per-point attributes its cost asks for.
// A bare cloud converts to a model without a grid or attributes: the
// backend then builds what its search needs at the first pass's distance.
#include <memory>

#include "fpps/normals.h"
#include "fpps/pass.h"
#include "fpps/point_cloud.h"

namespace fpps {

struct TargetGrid;  // the exact search's grid (internal: src/cloud/target_grid.h)

struct TargetModel {
  TargetModel() = default;
  TargetModel(const PointCloud& cloud) : points(&cloud) {}  // NOLINT: a bare target converts implicitly

  const PointCloud* points = nullptr;  // finite points; read while setTarget runs (backends keep what they need)
  // Built for sqrt(max_squared_distance) from `points`, for backends that
  // search a grid (Backend::searchesGrid); null: none (no finite distance,
  // too large, or a bare target).
  std::shared_ptr<const TargetGrid> grid;
  double max_squared_distance = 0;      // what `grid` was asked for (0: not known)
  FusedCost cost = FusedCost::Moments;  // the fused pass the passes will ask for
  // The same points' grid for another distance (odometry's coarse and fine
  // passes in turn), or null: for the host's normals where it is theirs.
  std::shared_ptr<const TargetGrid> other_grid;
  // Point-to-plane: one normal per point (4 floats, w = 0 where none), or
  // null: a backend that fuses the cost estimates them with normal_options
  // (its own pass, while setTarget runs: preparation).
  const Normals* normals = nullptr;
  NormalOptions normal_options;
};

// The model's points; std::invalid_argument naming an empty target.
const PointCloud& modelPoints(const TargetModel& model);

}  // namespace fpps
