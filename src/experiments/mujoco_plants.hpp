#pragma once
// The MuJoCo engines of the program's plants (mujoco_plants.cpp; without
// MuJoCo, mujoco_plants_none.cpp refuses).
#include <tendon/sim/plant_config.hpp>

#include "tendon/experiments/plants.hpp"

namespace tendon::experiments {

/// PlantConfig::engine for p (mujoco, mujoco-serial or mjcf) on `finger`
/// (the serial chain's links).
template <int N>
tendon::sim::PlantEngineFactory<N> mujoco_engine(const PlantChoice& p, const FingerSpec& finger);

/// Its instances for N = 1..6, in whichever of mujoco_plants.cpp and
/// mujoco_plants_none.cpp the build compiles.
#define TENDON_MUJOCO_ENGINE(N) \
  template tendon::sim::PlantEngineFactory<N> mujoco_engine<N>(const PlantChoice&, const FingerSpec&);
#define TENDON_MUJOCO_ENGINES \
  TENDON_MUJOCO_ENGINE(1)     \
  TENDON_MUJOCO_ENGINE(2)     \
  TENDON_MUJOCO_ENGINE(3)     \
  TENDON_MUJOCO_ENGINE(4)     \
  TENDON_MUJOCO_ENGINE(5)     \
  TENDON_MUJOCO_ENGINE(6)

}  // namespace tendon::experiments
