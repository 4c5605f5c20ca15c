#pragma once
// Which plant an experiment runs on (--plant): the native plant with either
// integrator, or MuJoCo integrating the generated twin, the generated serial
// chain, or the user's own model (--mjcf). The MuJoCo plants live in
// mujoco_plants.cpp, built when MuJoCo is found (TENDON_HAVE_MUJOCO).

#include <string>
#include <vector>

#include <Eigen/Core>

#include <tendon/sim/plant_config.hpp>

#include "tendon/experiments/finger.hpp"

namespace tendon::experiments {

enum class PlantKind { native, reference, mujoco, mujoco_serial, mjcf };

/// "native", "reference", "mujoco", "mujoco-serial", "mjcf".
const char* plant_kind_name(PlantKind k);

/// A user's MuJoCo model bound by names (--mjcf and its --mjcf-* options).
struct MjcfBinding {
  std::string file;
  std::vector<std::string> joints, motors, tendons;  // finger hinges, motor sliders, fixed tendons, in order
};

struct PlantChoice {
  PlantKind kind = PlantKind::native;
  double timestep = 0.0;  // MuJoCo's longest step [s]; 0: 1 ms (RK4) for the generated models, the model's own for mjcf
  MjcfBinding mjcf;       // kind == mjcf
};

/// The plant's name in reports: the kind, and the file for mjcf.
std::string plant_name(const PlantChoice& p);

/// True when this build has the MuJoCo plants.
bool have_mujoco();
/// "<what>: this tendon-sim was built without MuJoCo (install ...)".
std::string without_mujoco(const std::string& what);

/// Sets up c (built from `finger` by plant_config) to run on the chosen
/// plant: the integrator, or a MuJoCo engine (the serial chain takes the
/// finger's links). Error when the build has no MuJoCo.
template <int N>
void apply_plant(const PlantChoice& p, const FingerSpec& finger, tendon::sim::PlantConfig<N>& c);

/// What a user's model gives the finger: R read from its tendons'
/// coefficients, its actuators as equivalent motors (rho = 1 m/rad, R =
/// 1 ohm: K_t the actuator's force per volt, K_e its back-EMF damping over
/// K_t, b the slider's damping, J its mass, the force range as the current
/// limit, the control range as the rated voltage), the tendons' stiffness
/// and damping, the joints' inertia at the model's reference pose, their
/// damping and limits. `base` gives the rest (limits, K, gains, step,
/// sensors); with base == nullptr the built-in finger's defaults, with
/// f_max 80% of the weakest actuator's static force and f_min a twentieth
/// of it. Error (one line: the file, the element, the problem) when
/// the model cannot be bound or the library refuses its map.
FingerSpec finger_from_mjcf(const MjcfBinding& b, const FingerSpec* base);

/// The map R a user's model gives (its tendons' coefficients; at q = 0
/// when a tendon is spatial), not yet checked by the library (the map
/// command does); Error when the model cannot be bound, as finger_from_mjcf.
Eigen::MatrixXd map_from_mjcf(const MjcfBinding& b);

/// A user's model's moment arms at a pose: MuJoCo's (-ten_J of each
/// spatial tendon, a fixed tendon's coefficients) and the finger file's
/// polynomials fitted to them (finger_from_mjcf), with the fit's largest
/// error over the joint ranges and the largest change of an entry with the
/// other joints [m].
struct MjcfArms {
  Eigen::MatrixXd mujoco, fitted;  // N x (N+1) [m]
  bool spatial = false;            // a tendon is spatial (else both are the constant coefficients)
  double fit_error = 0.0, dependence = 0.0;
};
/// At pose q [rad] (one angle per named joint; Error otherwise).
MjcfArms mjcf_arms(const MjcfBinding& b, const Eigen::VectorXd& q);

}  // namespace tendon::experiments
