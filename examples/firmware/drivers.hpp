#pragma once
/// \file
/// The board's sensors and motor drivers, as the control tick meets them:
/// the functions a port fills in (drivers.cpp holds stubs to replace).
/// `finger` numbers the image's fingers from 0; arrays hold one value per
/// tendon or per joint, in the finger's order, in SI units. They are called
/// from the SysTick handler: they must return within the tick, and must not
/// block, allocate or take a lock that a lower-priority context may hold.

#ifndef TENDON_FW_SCALAR
#define TENDON_FW_SCALAR float
#endif

namespace fw {

/// The images' scalar (TENDON_FW_SCALAR): float on a Cortex-M4F, double on
/// a part whose FPU has double precision (Cortex-M7 fpv5-d16).
using Scalar = TENDON_FW_SCALAR;

namespace drivers {

/// Tendon tensions from the load cells [N], `tendons` values. \return
/// false if the read failed: the tick then treats the tensions as missing
/// (the controller's sensor fault and fault hold, docs/faults.md).
bool read_load_cells(int finger, Scalar* tension, int tendons) noexcept;

/// Actuator velocities, the rate of each tendon's motor-side end [m/s]
/// (positive pulls), from the motor encoders. \return false if the read failed
bool read_actuator_velocities(int finger, Scalar* velocity, int tendons) noexcept;

/// Joint angles from the joint encoders [rad]. \return false if the read failed
bool read_encoders(int finger, Scalar* angle, int joints) noexcept;

/// Motor voltages to the drivers [V], `tendons` values within
/// [-u_max, u_max] (the controller's safety settings clamp them).
void write_motor_voltages(int finger, const Scalar* voltage, int tendons) noexcept;

}  // namespace drivers
}  // namespace fw
