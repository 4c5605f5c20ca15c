#pragma once
/// \file
/// Umbrella header of the host-only simulation: the actuator model, the
/// plant configuration with its R2 default, and the plant. Not for a
/// firmware image (it uses the standard library and may throw at setup).

#include "tendon/sim/actuator.hpp"
#include "tendon/sim/plant_config.hpp"
#include "tendon/sim/plant.hpp"
