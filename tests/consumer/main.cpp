// Builds the R2 index map through the installed (or added) package and
// checks one identity; the exit status tells the test runner.
#include <tendon/tendon.hpp>

// The simulator's headers come with tendon::sim, the processor-in-the-loop
// link's with tendon::pil: linking tendon::tendon alone, as a firmware image
// does, must make neither visible.
#if __has_include(<tendon/sim/plant.hpp>) || __has_include(<tendon/sim.hpp>)
#error "tendon::tendon exposes the host-only simulator headers"
#endif
#if __has_include(<tendon/pil/link.hpp>) || __has_include(<tendon/pil.hpp>)
#error "tendon::tendon exposes the processor-in-the-loop headers"
#endif

int main() {
  const auto map = tendon::presets::r2_index<float>();
  if (!map) return 1;
  const tendon::TendonMap3f::TendonVector f =
      map->tensions(tendon::TendonMap3f::JointVector(0.1f, -0.05f, 0.02f), 10.0f);
  const float err = (map->joint_torques(f) - tendon::TendonMap3f::JointVector(0.1f, -0.05f, 0.02f)).norm();
  return err < 1e-4f ? 0 : 1;
}
