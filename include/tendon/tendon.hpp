#pragma once
/// \file
/// Umbrella header of the real-time core: everything a firmware image may
/// include (Eigen only; no heap, no exceptions, no I/O).

#include "tendon/status.hpp"
#include "tendon/tendon_map.hpp"
#include "tendon/pose_map.hpp"
#include "tendon/presets.hpp"
#include "tendon/tension_distribution.hpp"
#include "tendon/stiffness_law.hpp"
#include "tendon/settings_schema.hpp"
#include "tendon/controller_types.hpp"
#include "tendon/controller.hpp"
#include "tendon/joint_space_controller.hpp"
#include "tendon/tendon_space_controller.hpp"
#include "tendon/gain_design.hpp"
