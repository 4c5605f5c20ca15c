#pragma once
// Processor in the loop (host side): the step experiment with its
// controller on the fw_pil image under QEMU, the plant here, one frame pair
// per 1 ms tick of simulated time (tendon/pil.hpp), and the same run with the
// same controller on the host in float, to compare (docs/firmware.md).

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <tendon/pil.hpp>

#include "tendon/experiments/experiments.hpp"

namespace tendon::experiments {

/// A run that could not be carried out (QEMU missing or silent, the image
/// refused the configuration): exit status 1, the message says why.
struct PilError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct PilSettings {
  StepSettings step;  // the experiment (duration, finger, law, sensors, floor, plant)
  std::string image;  // the fw_pil ELF
  std::string qemu = "qemu-system-arm";
  int drop_frames = 0;     // data frames lost, in a row, once
  int corrupt_frames = 0;  // data frames corrupted (one byte flipped), in a row, once
  int stall_ms = 0;        // the link stalls this long: the frames due meanwhile arrive late, together
  double fault_at = 0.1;   // when the fault starts [s of simulated time]
  double timeout = 20.0;   // wall-clock seconds to wait for any one answer of the image
};

/// How one tick ran on the target (tendon::pil::Reply).
struct PilTick {
  tendon::pil::LinkState link = tendon::pil::LinkState::fresh;
  tendon::pil::Lost lost = tendon::pil::Lost::none;
  int status = 0;                  // tendon::ControlStatus
  std::uint32_t instructions = 0;  // the controller's update(); 0 on a coasting tick
};

struct PilResult {
  PilSettings settings;
  StepRun pil, host;  // the step with the controller on the target, and on the host in float
  std::vector<PilTick> ticks;
  tendon::pil::End end;  // the target's own counts
  double max_angle_diff_deg = 0, max_tension_diff_N = 0, max_command_diff_V = 0;
  std::uint32_t instructions_max = 0, instructions_p99 = 0, instructions_p50 = 0;
  int frames_lost_injected = 0;    // data frames the host dropped, corrupted or delayed
  int lost_ticks_before_hold = 0;  // the image's watchdog, as it said in its ready frame
  bool recovered = true;           // good frames returned and the finger ended within 0.1 deg of the host run
  int nonfinite_commands = 0, commands_outside_limits = 0;
  double u_max = 0;  // [V]
  double wall_s = 0;
};

/// Runs the step on the target and on the host. Throws Error for bad
/// settings (a missing image, an unsupported finger), PilError when the
/// run cannot go on.
PilResult run_pil(const PilSettings& s);

/// One row per tick: tick, link, lost, status, instructions.
void write_pil_ticks_csv(const PilResult& r, const std::string& path);

}  // namespace tendon::experiments
