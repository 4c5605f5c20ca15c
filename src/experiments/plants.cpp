// The plant choice (plants.hpp): names, and the native integrators; the
// MuJoCo engines come from mujoco_plants.cpp or, without MuJoCo, from
// mujoco_plants_none.cpp.
#include "tendon/experiments/plants.hpp"

#include "tendon/experiments/common.hpp"
#include "mujoco_plants.hpp"

namespace tendon::experiments {

const char* plant_kind_name(PlantKind k) {
  switch (k) {
    case PlantKind::native: return "native";
    case PlantKind::reference: return "reference";
    case PlantKind::mujoco: return "mujoco";
    case PlantKind::mujoco_serial: return "mujoco-serial";
    case PlantKind::mjcf: return "mjcf";
  }
  return "unknown";
}

std::string plant_name(const PlantChoice& p) {
  if (p.kind == PlantKind::mjcf) return "mjcf:" + p.mjcf.file;
  return plant_kind_name(p.kind);
}

std::string without_mujoco(const std::string& what) {
  return what +
         ": this tendon-sim was built without MuJoCo (install libmujoco-dev, libqhull-dev and libgl-dev, or run "
         "scripts/setup.sh, and build again)";
}

template <int N>
void apply_plant(const PlantChoice& p, const FingerSpec& finger, tendon::sim::PlantConfig<N>& c) {
  c.engine = nullptr;
  switch (p.kind) {
    case PlantKind::native: c.integrator = tendon::sim::PlantIntegrator::fast; return;
    case PlantKind::reference: c.integrator = tendon::sim::PlantIntegrator::reference; return;
    case PlantKind::mujoco:
    case PlantKind::mujoco_serial:
    case PlantKind::mjcf:
      if (!have_mujoco()) throw Error(without_mujoco(std::string("--plant ") + plant_kind_name(p.kind)));
      // A user's model (--mjcf) brings its own geometry (its spatial
      // tendons' moment arms are the finger's fit, finger_from_mjcf); the
      // generated models are built of fixed tendons.
      if (finger.pose_dependent() && p.kind != PlantKind::mjcf)
        throw Error(finger.source + ": --plant " + plant_kind_name(p.kind) +
                    " builds fixed tendons of constant moment arms; this finger's change with the pose (run it on "
                    "the native or reference plant)");
      c.engine = mujoco_engine<N>(p, finger);
      return;
  }
}

#define TENDON_APPLY_PLANT(N) \
  template void apply_plant<N>(const PlantChoice&, const FingerSpec&, tendon::sim::PlantConfig<N>&);
TENDON_APPLY_PLANT(1)
TENDON_APPLY_PLANT(2)
TENDON_APPLY_PLANT(3)
TENDON_APPLY_PLANT(4)
TENDON_APPLY_PLANT(5)
TENDON_APPLY_PLANT(6)
#undef TENDON_APPLY_PLANT

}  // namespace tendon::experiments
