#pragma once
/// \file
/// Umbrella header of the host-only simulation: the actuator model, the
/// plant configuration with its R2 default, the plant and the loop runner
/// (run_simulated, run_wall_clock). CMake target tendon::sim, which keeps
/// these headers out of a firmware image's reach: they use the standard
/// library and may throw at setup.

#include "tendon/sim/actuator.hpp"
#include "tendon/sim/loop.hpp"
#include "tendon/sim/plant.hpp"
#include "tendon/sim/plant_config.hpp"
