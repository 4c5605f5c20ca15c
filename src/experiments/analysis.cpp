#include "tendon/experiments/analysis.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

namespace tendon::experiments {

const char* law_name(Law law) { return law == Law::joint_space ? "joint" : "tendon"; }

LawGain joint_space_gain(const Eigen::VectorXd& kp) {
  LawGain g;
  g.law = Law::joint_space;
  g.kp_joint = kp;
  return g;
}

LawGain joint_space_gain(int n, double kp) { return joint_space_gain(Eigen::VectorXd::Constant(n, kp)); }

LawGain tendon_space_gain(double kp) {
  LawGain g;
  g.law = Law::tendon_space;
  g.kp_tendon = kp;
  return g;
}

Eigen::MatrixXd system_matrix(const LoopModel& m, const LawGain& gain) {
  const double denom = 1.0 / m.dc_gain + m.kd;
  const Eigen::Index n = m.K.size();
  Eigen::VectorXd kt(n);  // the diagonal of K~
  if (gain.law == Law::joint_space) {
    if (gain.kp_joint.size() != n)
      throw std::invalid_argument("joint-space gain: " + std::to_string(gain.kp_joint.size()) + " values of k_p for " +
                                  std::to_string(n) + " joints");
    for (Eigen::Index j = 0; j < n; ++j) kt(j) = gain.kp_joint(j) / denom * m.K(j);
    return Eigen::MatrixXd(kt.asDiagonal());
  }
  kt = gain.kp_tendon / denom * m.K;
  const Eigen::MatrixXd Kt = kt.asDiagonal();
  const Eigen::MatrixXd rrt = m.R * m.R.transpose();
  return rrt.inverse() * Kt;
}

Eigen::VectorXd analytic_poles(const LoopModel& m, const LawGain& gain) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(system_matrix(m, gain));
  Eigen::VectorXd p = es.eigenvalues().real();
  std::sort(p.data(), p.data() + p.size());
  return p;
}

const char* rule_name(GainRule r) {
  switch (r) {
    case GainRule::fastest_pole: return "fastest-pole";
    case GainRule::tension_gain: return "tension-gain";
    case GainRule::every_joint_pole: return "every-joint-pole";
  }
  return "unknown";
}

Eigen::VectorXd joint_poles_at(const LoopModel& m, double pole) {
  const double denom = 1.0 / m.dc_gain + m.kd;
  Eigen::VectorXd kp(m.K.size());
  for (Eigen::Index j = 0; j < kp.size(); ++j) kp(j) = pole * denom / m.K(j);
  return kp;
}

GainChoice choose_gains(const LoopModel& m, GainRule rule, double value) {
  GainChoice g;
  const auto n = static_cast<int>(m.K.size());
  const double denom = 1.0 / m.dc_gain + m.kd;
  std::ostringstream os;
  os << "same k_d and K for both laws; ";
  // Poles scale linearly with k_p: find the tendon-space law's fastest pole at k_p = 1.
  const double tendon_fastest_at_1 = analytic_poles(m, tendon_space_gain(1.0)).maxCoeff();
  switch (rule) {
    case GainRule::fastest_pole:
      g.kp_joint = Eigen::VectorXd::Constant(n, value / analytic_poles(m, joint_space_gain(n, 1.0)).maxCoeff());
      g.kp_tendon = value / tendon_fastest_at_1;
      os << "each law's k_p puts the fastest pole of its analytic closed loop ((27) tendon space, (35) joint "
            "space) at "
         << value << " rad/s";
      break;
    case GainRule::tension_gain: {
      g.kp_tendon = value * denom / m.tendon_stiffness;
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(m.R * m.R.transpose());
      g.kp_joint = Eigen::VectorXd::Constant(n, g.kp_tendon / es.eigenvalues().maxCoeff());
      os << "equal peak tension-feedback gain: tendon space k_p I and joint space P^T K_p P have the same largest "
            "eigenvalue (k_p,joint = k_p,tendon / lambda_max(R R^T)), with the tendon tension loop at "
         << value << " rad/s";
      break;
    }
    case GainRule::every_joint_pole:
      g.kp_joint = joint_poles_at(m, value);
      g.kp_tendon = value / tendon_fastest_at_1;
      os << "joint space: each joint's k_p puts its pole of (35) at " << value
         << " rad/s; tendon space: k_p puts the fastest pole of (27) there";
      break;
  }
  g.kp_internal = g.kp_tendon;
  g.fastest_pole =
      std::max(analytic_poles(m, g.joint_gain()).maxCoeff(), analytic_poles(m, g.tendon_gain()).maxCoeff());
  g.tension_pole = m.tendon_stiffness * g.kp_tendon / denom;
  os << "; joint-space k_pi = tendon-space k_p";
  g.rule = os.str();
  return g;
}

Eigen::VectorXd analytic_response(const LoopModel& m, const LawGain& gain, const Eigen::VectorXd& q0,
                                  const Eigen::VectorXd& q_d, double t) {
  const Eigen::MatrixXd A = system_matrix(m, gain);
  Eigen::EigenSolver<Eigen::MatrixXd> es(A);
  const Eigen::MatrixXd V = es.eigenvectors().real();
  const Eigen::VectorXd lambda = es.eigenvalues().real();
  const Eigen::VectorXd decay = (-lambda * t).array().exp();
  return q_d + V * decay.asDiagonal() * V.inverse() * (q0 - q_d);
}

double analytic_settling_time(const LoopModel& m, const LawGain& gain, const Eigen::VectorXd& q0,
                              const Eigen::VectorXd& q_d, int j) {
  const double step = q_d(j) - q0(j);
  const double band = std::abs(step) > 0 ? 0.02 * std::abs(step) : M_PI / 180.0;
  const Eigen::MatrixXd A = system_matrix(m, gain);
  Eigen::EigenSolver<Eigen::MatrixXd> es(A);
  const Eigen::MatrixXd V = es.eigenvectors().real();
  const Eigen::VectorXd lambda = es.eigenvalues().real();
  const Eigen::VectorXd c = V.inverse() * (q0 - q_d);
  double last_outside = 0.0;
  const double dt = 1e-3, horizon = 120.0;
  for (double t = 0.0; t <= horizon; t += dt) {
    double e = 0.0;
    for (Eigen::Index i = 0; i < lambda.size(); ++i) e += V(j, i) * c(i) * std::exp(-lambda(i) * t);
    if (std::abs(e) > band) last_outside = t + dt;
  }
  return last_outside >= horizon ? -1.0 : last_outside;
}

JointStepMetrics step_metrics(const std::vector<double>& t, const std::vector<double>& q, double t0, double t1,
                              double start, double target) {
  JointStepMetrics r;
  r.start = start;
  r.target = target;
  const double step = target - start;
  const double dir = step > 0 ? 1.0 : (step < 0 ? -1.0 : 0.0);
  const double band = std::abs(step) > 0 ? 0.02 * std::abs(step) : M_PI / 180.0;
  double last_outside = t0;
  bool any = false;
  bool outside_at_end = false;
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] < t0 || t[k] >= t1) continue;
    any = true;
    const double e = q[k] - target;
    if (std::abs(e) > band) {
      last_outside = t[k];
      outside_at_end = true;
    } else {
      outside_at_end = false;
    }
    if (dir != 0) {
      r.overshoot = std::max(r.overshoot, dir * e);
      r.wrong_way = std::max(r.wrong_way, -dir * (q[k] - start));
    } else {
      r.max_deviation = std::max(r.max_deviation, std::abs(q[k] - start));
    }
  }
  if (any && !outside_at_end) r.settling_time = last_outside - t0;
  return r;
}

}  // namespace tendon::experiments
