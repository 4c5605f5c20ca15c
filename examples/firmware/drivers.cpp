/// \file
/// Stubs of the board's drivers (drivers.hpp): replace each body with the
/// calls of your board's load-cell ADC, encoder and motor-driver code.
/// Until then every read fails, so each controller runs its fault hold and
/// commands 0 V: an image flashed before its drivers exist keeps its
/// motors still.

#include "drivers.hpp"

namespace {

// Where the stub leaves the commands, for a debugger to read: a port
// writes the drivers' registers (PWM compare values, a DAC) instead.
constexpr int kMaxFingers = 3;
constexpr int kMaxTendons = 5;
volatile fw::Scalar motor_voltage[kMaxFingers][kMaxTendons];

}  // namespace

namespace fw::drivers {

bool read_load_cells(int /*finger*/, Scalar* /*tension*/, int /*tendons*/) noexcept { return false; }

bool read_actuator_velocities(int /*finger*/, Scalar* /*velocity*/, int /*tendons*/) noexcept { return false; }

bool read_encoders(int /*finger*/, Scalar* /*angle*/, int /*joints*/) noexcept { return false; }

void write_motor_voltages(int finger, const Scalar* voltage, int tendons) noexcept {
  if (finger < 0 || finger >= kMaxFingers) return;
  for (int i = 0; i < tendons && i < kMaxTendons; ++i) motor_voltage[finger][i] = voltage[i];
}

}  // namespace fw::drivers
