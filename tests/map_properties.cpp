// The shape-free half of the map properties (map_properties.hpp): the
// comparisons, in double with dynamic-size matrices, compiled once.
#include "map_properties.hpp"

#include <gtest/gtest.h>

namespace tendon_test::map_properties {

double unit_tol(double eps, double cond) { return 64.0 * eps * cond * cond; }

void expect_null_space_and_identities(const MapView& map, const Eigen::VectorXd& w, double w_ratio, double condition,
                                      double eps, int c) {
  const double tol = unit_tol(eps, condition);
  const Eigen::MatrixXd& Rd = map.R;
  const Eigen::MatrixXd& Wd = map.W;
  const Eigen::Index n = Rd.rows();
  // The all-positive unit null vector is unique: it must be the drawn one.
  EXPECT_LT((Wd.transpose() - w).cwiseAbs().maxCoeff(), tol) << "case " << c;
  EXPECT_GT(map.w_min, 0.0);
  const double rscale = Rd.cwiseAbs().maxCoeff();
  EXPECT_LT((Rd * Wd.transpose()).cwiseAbs().maxCoeff(), tol * rscale);
  // Products with R^+ [1/m] carry its scale: W R^+ = 0 to eps |R^+|.
  const double ptol = tol * (1.0 + map.pseudo_inverse.cwiseAbs().maxCoeff());
  EXPECT_LT((map.P * map.P_inverse - Eigen::MatrixXd::Identity(n + 1, n + 1)).cwiseAbs().maxCoeff(), ptol);
  EXPECT_LT((Rd * map.pseudo_inverse - Eigen::MatrixXd::Identity(n, n)).cwiseAbs().maxCoeff(), ptol);
  EXPECT_NEAR(map.w_ratio, w_ratio, tol * w_ratio * 10.0);
}

}  // namespace tendon_test::map_properties
