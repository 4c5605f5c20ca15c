#pragma once
// The gain design recomputed in double from the paper's formulas, for the
// tests of tendon::design_gains (test_gain_design.cpp, gain_design_shapes.cpp):
// Eigen's dynamic, non-symmetric eigen-solver on the matrices of (27) and
// (33) as the paper writes them, unsymmetrised. Compiled once.
#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Core>
#include <tendon/gain_design.hpp>

namespace tendon_test {

/// Real parts of the eigenvalues of a, ascending; the largest imaginary part goes to *imag.
Eigen::VectorXd real_eigenvalues(const Eigen::MatrixXd& a, double* imag);

/// (35), (27) with A = (R R^T)^-1 K~, and (33), whose poles s solve
/// det(K_p + s b (k_t R R^T)^-1) = 0.
struct Reference {
  double b = 0;  // G(0)^-1 + k_d [V·s/m]
  Eigen::VectorXd kp_joint, joint_poles, tendon_poles, torque_poles;
  double kp_tendon = 0, tension_pole = 0, kp_internal = 0, internal_pole = 0;
  double max_imag = 0;  // of both eigen-solves: zero up to rounding, the poles are real

  double fastest_force() const { return std::max({torque_poles.maxCoeff(), tension_pole, internal_pole}); }
  double fastest() const { return std::max({fastest_force(), joint_poles.maxCoeff(), tendon_poles.maxCoeff()}); }
};

Reference reference(const Eigen::MatrixXd& R, const Eigen::VectorXd& K, double dc_gain, double kt,
                    const Eigen::VectorXd& poles, double internal_pole, double kd_target);

template <int N, class S>
Reference reference(const tendon::TendonMap<N, S>& map, const tendon::ActuatorModel<S>& a,
                    const Eigen::Matrix<S, N, 1>& K, const tendon::GainTargets<N, S>& t) {
  return reference(map.R().template cast<double>(), K.template cast<double>(), double(a.dc_gain),
                   double(a.tendon_stiffness), t.joint_poles.template cast<double>(), double(t.internal_pole),
                   double(t.kd));
}

inline double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

/// Largest relative difference, element by element.
template <class A>
double max_rel(const A& got, const Eigen::VectorXd& want) {
  double worst = 0;
  for (Eigen::Index i = 0; i < want.size(); ++i) worst = std::max(worst, rel(double(got(i)), want(i)));
  return worst;
}

inline double log_uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::exp(std::uniform_real_distribution<double>(std::log(lo), std::log(hi))(rng));
}

}  // namespace tendon_test
