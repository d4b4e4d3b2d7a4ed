#pragma once
// Anderson acceleration of ICP's fixed point (AA-ICP; Zhang, Yao, Deng,
// "Fast and Robust Iterative Closest Point", 2021): ICP is x <- G(x) on the
// pose; from the last m steps' residuals f = G(x) - x it extrapolates
//   x' = G(x_k) - sum_j theta_j dG_j,  theta = argmin |f_k - sum_j theta_j df_j|,
// with poses as (rotation vector, translation). The caller keeps the
// safeguard: an extrapolated pose that fits worse than the one before it is
// dropped for the plain step, and the history with it.
#include <Eigen/Core>

namespace fpps {

class AndersonAcceleration {
 public:
  explicit AndersonAcceleration(int history) : m_(history) {}
  bool enabled() const { return m_ > 0; }
  void reset() { count_ = oldest_ = 0, have_last_ = false; }
  // The next pose from x and g = G(x), the plain step's result.
  Eigen::Matrix4d next(const Eigen::Matrix4d& x, const Eigen::Matrix4d& g);

 private:
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  int m_, count_ = 0, oldest_ = 0;  // differences held, and the column the next replaces once full
  bool have_last_ = false;
  Vector6d last_g_, last_f_;
  Eigen::Matrix<double, 6, Eigen::Dynamic> dg_, df_;
};

}  // namespace fpps
