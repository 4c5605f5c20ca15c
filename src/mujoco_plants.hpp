#pragma once
// The MuJoCo engines of the program's plants (mujoco_plants.cpp; without
// MuJoCo, mujoco_plants_none.cpp refuses).
#include <tendon/sim/plant_config.hpp>

#include "plants.hpp"

namespace tendon_cli {

/// PlantConfig::engine for p (mujoco, mujoco-serial or mjcf) on `finger`
/// (the serial chain's links); c is the configuration the plant will be
/// built from.
template <int N>
tendon::sim::PlantEngineFactory<N> mujoco_engine(const PlantChoice& p, const FingerSpec& finger,
                                                 const tendon::sim::PlantConfig<N>& c);

}  // namespace tendon_cli
