#pragma once
/// \file
/// What the controllers read from the simulated plant (host only), and how
/// its sensors can fail. The sensor model: docs/plant.md#model (Sensors).

#include <Eigen/Core>

namespace tendon::sim {

/// What the controllers see, refreshed at the end of every step.
template <int N>
struct SensorReadings {
  Eigen::Matrix<double, N + 1, 1> tension = Eigen::Matrix<double, N + 1, 1>::Zero();            ///< load cells f [N]
  Eigen::Matrix<double, N + 1, 1> actuator_position = Eigen::Matrix<double, N + 1, 1>::Zero();  ///< x [m]
  Eigen::Matrix<double, N + 1, 1> actuator_velocity = Eigen::Matrix<double, N + 1, 1>::Zero();  ///< xdot [m/s]
  Eigen::Matrix<double, N, 1> joint_angle = Eigen::Matrix<double, N, 1>::Zero();                ///< q [rad]
  double time = 0.0;                                                                            ///< [s]
};

/// Sensor groups, for fault injection.
enum class SensorChannel { tension, actuator_position, actuator_velocity, joint_angle };

/// What a faulty sensor does.
enum class SensorFaultKind {
  none,          ///< healthy
  stuck,         ///< repeats the reading it had when the fault was set
  not_a_number,  ///< reads NaN
  offset         ///< reads the healthy value plus SensorFault::offset
};

/// One sensor's fault.
struct SensorFault {
  SensorFaultKind kind = SensorFaultKind::none;
  double offset = 0.0;  ///< for SensorFaultKind::offset [unit of the channel]
};

/// Name of a fault kind.
inline const char* to_string(SensorFaultKind k) noexcept {
  switch (k) {
    case SensorFaultKind::none: return "none";
    case SensorFaultKind::stuck: return "stuck";
    case SensorFaultKind::not_a_number: return "not_a_number";
    case SensorFaultKind::offset: return "offset";
  }
  return "unknown";
}

}  // namespace tendon::sim
