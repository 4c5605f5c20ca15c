#pragma once
/// \file
/// A short fixed log of sensor readings that stands in for the finger's
/// sensors in the self-test (control_loop.hpp): measured tendon tensions [N], actuator
/// velocities [m/s] and joint angles [rad], as the R2 index finger closing
/// towards q_d = (0, 0.785, 1.571) rad would report them, with one bad
/// reading (a NaN tension, as from a failed sensor read) to exercise the
/// controller's fault hold. Host and target code.

#include <limits>

#include <tendon/tendon.hpp>

namespace fw {

inline constexpr int kSensorSamples = 8;

// Rows: f1..f4 [N], xdot1..xdot4 [m/s], q1..q3 [rad]. Stored as float for
// both scalars, so that a double build reads the same numbers.
inline constexpr float kSensorLog[kSensorSamples][11] = {
    {12.0f, 24.0f, 18.5f, 17.0f, 0.0000f, 0.0000f, 0.0000f, 0.0000f, 0.000f, 0.000f, 0.000f},
    {12.6f, 31.2f, 29.4f, 12.1f, 0.0021f, -0.0012f, 0.0034f, -0.0030f, 0.004f, 0.090f, 0.170f},
    {13.1f, 36.8f, 35.9f, 10.2f, 0.0033f, -0.0021f, 0.0052f, -0.0047f, 0.007f, 0.210f, 0.420f},
    {12.9f, 39.5f, 40.3f, 9.4f, 0.0030f, -0.0024f, 0.0049f, -0.0045f, 0.006f, 0.340f, 0.700f},
    {12.2f, 38.1f, 41.0f, 9.1f, 0.0022f, -0.0019f, 0.0037f, -0.0036f, 0.004f, 0.470f, 0.960f},
    {11.8f, 33.4f, std::numeric_limits<float>::quiet_NaN(), 9.0f, 0.0015f, -0.0013f, 0.0025f, -0.0024f, 0.002f, 0.580f,
     1.170f},
    {11.2f, 27.9f, 33.6f, 9.3f, 0.0008f, -0.0007f, 0.0013f, -0.0012f, 0.001f, 0.670f, 1.350f},
    {10.9f, 23.5f, 28.8f, 9.6f, 0.0003f, -0.0002f, 0.0004f, -0.0004f, 0.000f, 0.730f, 1.470f},
};

/// Sample k of the log (0 <= k < kSensorSamples) as controller input, in Scalar S.
template <class S>
tendon::ControllerInput<3, S> sensor_sample(int k) noexcept {
  const float* r = kSensorLog[k];
  tendon::ControllerInput<3, S> in;
  in.tension << S(r[0]), S(r[1]), S(r[2]), S(r[3]);
  in.actuator_velocity << S(r[4]), S(r[5]), S(r[6]), S(r[7]);
  in.joint_angle << S(r[8]), S(r[9]), S(r[10]);
  return in;
}

}  // namespace fw
