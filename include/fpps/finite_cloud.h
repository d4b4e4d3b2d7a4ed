#pragma once
// A cloud as given and its finite points, which share storage when every
// point is finite (the usual case: a map or scan of 200k points is neither
// copied nor indexed again). One pass checks the points and measures them.
#include <cstddef>
#include <memory>
#include <vector>

#include "fpps/point_cloud.h"

namespace fpps {

class FiniteCloud {
 public:
  // Takes the cloud; throws std::invalid_argument naming `what` ("source",
  // "target") when a finite point lies over 1e6 m from the origin.
  void set(PointCloud&& cloud, const char* what);
  void set(const PointCloud& cloud, const char* what);
  void set(std::shared_ptr<const PointCloud> cloud, const char* what);  // shared, not copied
  const PointCloud& given() const { return *given_; }
  const PointCloud& finite() const { return all_finite_ ? *given_ : finite_; }
  // The given index of finite point i.
  std::size_t givenIndex(std::size_t i) const { return all_finite_ ? i : kept_[i]; }
  std::size_t skipped() const { return given_->size() - finite().size(); }
  double maxNorm() const { return max_norm_; }  // of the finite points (0 when none)

 private:
  std::shared_ptr<const PointCloud> given_ = std::make_shared<const PointCloud>();
  std::shared_ptr<PointCloud> copy_;  // the last copy made, refilled in place while no one else holds it
  PointCloud finite_;                 // unused while all are finite
  std::vector<std::size_t> kept_;     // finite point -> given index (likewise)
  bool all_finite_ = true;
  double max_norm_ = 0;
  void survey(const char* what);
};

}  // namespace fpps
