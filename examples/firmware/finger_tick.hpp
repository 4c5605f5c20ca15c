#pragma once
/// \file
/// One control tick of one finger, as every image runs it: the readings
/// from the board's drivers (drivers.hpp), the controller's update, the
/// motor voltages back to the drivers. Target code; no I/O, no heap.

#include <limits>

#include <tendon/tendon.hpp>

#include "drivers.hpp"

namespace fw {

/// True for the statuses of a tick in which the controller did not run its
/// law (it held: sensor_fault, reference_fault, pose_fault).
inline bool is_fault(tendon::ControlStatus s) noexcept {
  return s == tendon::ControlStatus::sensor_fault || s == tendon::ControlStatus::reference_fault ||
         s == tendon::ControlStatus::pose_fault;
}

/// Finger `finger`'s readings. A failed read leaves NaN in its values,
/// which the controller takes for a sensor fault (its fault hold).
template <int N>
void read_sensors(int finger, tendon::ControllerInput<N, Scalar>& in) noexcept {
  constexpr Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  if (!drivers::read_load_cells(finger, in.tension.data(), N + 1)) in.tension.setConstant(nan);
  if (!drivers::read_actuator_velocities(finger, in.actuator_velocity.data(), N + 1))
    in.actuator_velocity.setConstant(nan);
  if (!drivers::read_encoders(finger, in.joint_angle.data(), N)) in.joint_angle.setConstant(nan);
  in.interval = Scalar(0);  // one SysTick period, dt (a port that measures the period passes it here)
}

/// Finger `finger`'s motor voltages to its drivers.
template <int N>
void write_motors(int finger, const tendon::ControllerOutput<N, Scalar>& out) noexcept {
  drivers::write_motor_voltages(finger, out.u.data(), N + 1);
}

/// One tick of finger `finger`: read, update towards `ref`, write. \return
/// the controller's status (out holds everything the tick computed)
template <class Controller>
tendon::ControlStatus finger_tick(int finger, Controller& controller, const typename Controller::Reference& ref,
                                  typename Controller::Output& out) noexcept {
  typename Controller::Input in;
  read_sensors(finger, in);
  const tendon::ControlStatus status = controller.update(in, ref, out);
  write_motors(finger, out);
  return status;
}

}  // namespace fw
