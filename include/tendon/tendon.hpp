#pragma once
/// \file
/// Umbrella header of the real-time core: everything a firmware image may
/// include (Eigen only; no heap, no exceptions, no I/O).

#include "tendon/status.hpp"
#include "tendon/tendon_map.hpp"
#include "tendon/presets.hpp"
#include "tendon/tension_distribution.hpp"
