#pragma once
/// \file
/// A short fixed log of sensor readings that stands in for the finger's
/// sensors in the firmware images: measured tendon tensions [N], actuator
/// velocities [m/s] and joint angles [rad], as a finger slowly closing
/// would report them. Host and target code.

#include <tendon/tendon.hpp>

namespace fw {

/// One set of sensor readings.
template <class S>
struct SensorSample {
  typename tendon::TendonMap<3, S>::TendonVector tension;            ///< f [N]
  typename tendon::TendonMap<3, S>::TendonVector actuator_velocity;  ///< xdot [m/s]
  typename tendon::TendonMap<3, S>::JointVector joint_angle;         ///< q [rad]
};

inline constexpr int kSensorSamples = 8;

// Rows: f1..f4 [N], xdot1..xdot4 [m/s], q1..q3 [rad]. Stored as float for
// both scalars, so that a double build reads the same numbers.
inline constexpr float kSensorLog[kSensorSamples][11] = {
    {20.0f, 31.0f, 25.5f, 25.0f, 0.000f, 0.000f, 0.000f, 0.000f, 0.00f, 0.00f, 0.00f},
    {20.4f, 32.1f, 26.0f, 24.2f, 0.002f, -0.001f, 0.003f, -0.002f, 0.01f, 0.05f, 0.04f},
    {21.1f, 34.0f, 27.2f, 23.9f, 0.003f, -0.002f, 0.004f, -0.003f, 0.02f, 0.10f, 0.08f},
    {21.9f, 36.4f, 28.1f, 23.1f, 0.003f, -0.003f, 0.004f, -0.003f, 0.03f, 0.15f, 0.12f},
    {22.2f, 38.9f, 29.5f, 22.6f, 0.002f, -0.003f, 0.003f, -0.002f, 0.05f, 0.20f, 0.16f},
    {22.8f, 40.2f, 30.3f, 22.0f, 0.001f, -0.002f, 0.002f, -0.001f, 0.06f, 0.26f, 0.19f},
    {23.0f, 41.7f, 31.2f, 21.4f, 0.000f, -0.001f, 0.001f, -0.001f, 0.07f, 0.31f, 0.22f},
    {23.1f, 42.5f, 31.6f, 21.2f, -0.001f, 0.000f, 0.000f, 0.000f, 0.08f, 0.35f, 0.25f},
};

/// Sample k of the log (0 <= k < kSensorSamples), in Scalar S.
template <class S>
SensorSample<S> sensor_sample(int k) noexcept {
  const float* r = kSensorLog[k];
  SensorSample<S> s;
  s.tension << S(r[0]), S(r[1]), S(r[2]), S(r[3]);
  s.actuator_velocity << S(r[4]), S(r[5]), S(r[6]), S(r[7]);
  s.joint_angle << S(r[8]), S(r[9]), S(r[10]);
  return s;
}

}  // namespace fw
