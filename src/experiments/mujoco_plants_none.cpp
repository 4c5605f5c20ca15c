// A build without MuJoCo: the MuJoCo plants and --mjcf refuse (plants.cpp
// says why before it gets here).
#include "tendon/experiments/common.hpp"
#include "mujoco_plants.hpp"

namespace tendon::experiments {

bool have_mujoco() { return false; }

template <int N>
tendon::sim::PlantEngineFactory<N> mujoco_engine(const PlantChoice&, const FingerSpec&) {
  throw Error(without_mujoco("--plant"));
}

FingerSpec finger_from_mjcf(const MjcfBinding& b, const FingerSpec*) { throw Error(without_mujoco(b.file)); }

Eigen::MatrixXd map_from_mjcf(const MjcfBinding& b) { return finger_from_mjcf(b, nullptr).R; }

MjcfArms mjcf_arms(const MjcfBinding& b, const Eigen::VectorXd&) { throw Error(without_mujoco(b.file)); }

TENDON_MUJOCO_ENGINES

}  // namespace tendon::experiments
