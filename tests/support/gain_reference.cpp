#include "gain_reference.hpp"

#include <Eigen/Dense>

namespace tendon_test {

Eigen::VectorXd real_eigenvalues(const Eigen::MatrixXd& a, double* imag) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(a, false);
  Eigen::VectorXd re = es.eigenvalues().real();
  *imag = es.eigenvalues().imag().cwiseAbs().maxCoeff();
  std::sort(re.data(), re.data() + re.size());
  return re;
}

Reference reference(const Eigen::MatrixXd& R, const Eigen::VectorXd& K, double dc_gain, double kt,
                    const Eigen::VectorXd& poles, double internal_pole, double kd_target) {
  Reference r;
  const double kd = kd_target > 0 ? kd_target : 1.0 / dc_gain;
  r.b = 1.0 / dc_gain + kd;
  const Eigen::MatrixXd RRt = R * R.transpose();
  r.kp_joint = (poles * r.b).cwiseQuotient(K);
  r.joint_poles = r.kp_joint.cwiseProduct(K) / r.b;
  // (27): eigenvalues of (R R^T)^-1 K~ with K~ = k_p K / b; k_p puts the
  // fastest at the fastest wanted joint pole.
  double im1 = 0, im2 = 0;
  const Eigen::VectorXd lam = real_eigenvalues(RRt.inverse() * Eigen::MatrixXd(K.asDiagonal()), &im1);
  r.kp_tendon = poles.maxCoeff() * r.b / lam.maxCoeff();
  r.tendon_poles = lam * (r.kp_tendon / r.b);
  r.tension_pole = kt * r.kp_tendon / r.b;  // (25)
  // (33): s tau = -(b (k_t R R^T)^-1)^-1 K_p tau.
  const Eigen::MatrixXd A = (r.b * (kt * RRt).inverse()).inverse() * Eigen::MatrixXd(r.kp_joint.asDiagonal());
  r.torque_poles = real_eigenvalues(A, &im2);
  r.max_imag = std::max(im1 / lam.maxCoeff(), im2 / r.torque_poles.maxCoeff());
  r.kp_internal = internal_pole > 0 ? internal_pole * r.b / kt : r.kp_tendon;
  r.internal_pole = kt * r.kp_internal / r.b;
  return r;
}

}  // namespace tendon_test
