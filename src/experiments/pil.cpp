#include "tendon/experiments/pil.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <vector>

#include "tendon/experiments/common.hpp"
#include "tendon/experiments/csv.hpp"
#include "experiment_joints.hpp"  // generated
#include "experiments_impl.hpp"

namespace tendon::pil {
// step_with()'s view of the float controller (experiments_impl.hpp).
template <int N>
tendon::FloorSettings<> floor_of(const Controller<N>& c) {
  const auto& f = c.floor();
  return {static_cast<double>(f.motor_dc_gain), static_cast<double>(f.stall_voltage), static_cast<double>(f.offset)};
}
template <int N>
tendon::TensionLoopSettings<> tension_loop_of(const Controller<N>& c) {
  const auto& t = c.tension();
  return {static_cast<double>(t.feedforward), static_cast<double>(t.ki), static_cast<double>(t.integral_limit)};
}
template <int N>
tendon::experiments::IntegratorFacts stiffness_of(const Controller<N>& c) {
  const auto& s = c.stiffness();
  return {static_cast<double>(s.ki), static_cast<double>(s.integrator_limit),
          Eigen::VectorXd(s.response_pole.template cast<double>())};
}
// It follows the moment arms it was configured with (the Arms frames), not
// the setup's in double.
template <int N, class SetupArms>
tendon::ControlStatus update_at_pose(Controller<N>& c, const SetupArms&, const typename Controller<N>::Input& in,
                                     const typename Controller<N>::Reference& ref,
                                     typename Controller<N>::Output& out) {
  return c.update(in, ref, out);
}
}  // namespace tendon::pil

namespace tendon::experiments {

namespace {

using tendon::pil::LinkState;

// qemu-system-arm with the image, UART 0 on its stdin and stdout.
class Qemu {
 public:
  Qemu(const std::string& qemu, const std::string& image, double timeout) : timeout_(timeout) {
    int in[2], out[2];
    if (pipe(in) != 0 || pipe(out) != 0) throw PilError("pil: cannot create pipes");
    char tmpl[] = "/tmp/tendon-pil-qemu-XXXXXX";
    const int err = mkstemp(tmpl);
    if (err < 0) throw PilError("pil: cannot create a file for QEMU's messages");
    err_path_ = tmpl;
    std::vector<std::string> args = {qemu,      "-M",    "mps2-an386", "-nographic",         "-monitor", "none",
                                     "-serial", "stdio", "-icount",    "shift=10,sleep=off", "-kernel",  image};
    pid_ = fork();
    if (pid_ < 0) throw PilError("pil: cannot fork");
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGTERM);  // QEMU ends with this program, however it ends
      dup2(in[0], 0);
      dup2(out[1], 1);
      dup2(err, 2);
      close(in[1]);
      close(out[0]);
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execvp(argv[0], argv.data());
      std::fprintf(stderr, "cannot run %s: %s\n", argv[0], std::strerror(errno));
      _exit(127);
    }
    close(in[0]);
    close(out[1]);
    close(err);
    to_ = in[1];
    from_ = out[0];
  }
  Qemu(const Qemu&) = delete;
  Qemu& operator=(const Qemu&) = delete;
  ~Qemu() {
    close(to_);
    close(from_);
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      int st = 0;
      waitpid(pid_, &st, 0);
    }
    std::remove(err_path_.c_str());
  }

  void send(const std::uint8_t* p, std::size_t n) {
    while (n > 0) {
      const ssize_t w = write(to_, p, n);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) throw PilError(died("stopped reading"));
      p += w;
      n -= static_cast<std::size_t>(w);
    }
  }

  // The next frame from the image whose CRC matched; a bad one is an error
  // (the link back is not faulted).
  void receive(const char* waiting_for) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_);
    for (;;) {
      while (pos_ < fill_) {
        if (rx_.push(buf_[pos_++])) {
          if (rx_.status() != tendon::pil::link::FrameStatus::ok)
            throw PilError("pil: a corrupt frame came back from the image while waiting for " +
                           std::string(waiting_for));
          return;
        }
      }
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        char t[32];
        std::snprintf(t, sizeof t, "%g", timeout_);
        throw PilError("pil: no answer from the image within " + std::string(t) + " s while waiting for " +
                       waiting_for + " (is it fw_pil?)" + qemu_says());
      }
      pollfd p{from_, POLLIN, 0};
      const int r = poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1000)));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) continue;
      const ssize_t got = read(from_, buf_, sizeof buf_);
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) throw PilError(died("ended"));
      fill_ = static_cast<std::size_t>(got);
      pos_ = 0;
    }
  }
  const std::uint8_t* payload() const { return rx_.payload(); }
  std::size_t length() const { return rx_.length(); }

 private:
  std::string qemu_says() const {
    std::ifstream f(err_path_);
    std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
    std::replace(text.begin(), text.end(), '\n', ' ');  // one line
    return text.empty() ? std::string() : "; QEMU said: " + text;
  }
  std::string died(const char* what) const {
    return std::string("pil: QEMU ") + what + " during the run" + qemu_says();
  }

  double timeout_;
  pid_t pid_ = -1;
  int to_ = -1, from_ = -1;
  std::string err_path_;
  tendon::pil::link::FrameReceiver rx_;
  std::uint8_t buf_[4096];
  std::size_t fill_ = 0, pos_ = 0;
};

// The link and what it saw, shared by the copies of the remote controller.
struct Session {
  Qemu* qemu = nullptr;
  const PilSettings* settings = nullptr;
  std::uint32_t tick = 0;
  std::int64_t fault_tick = 0;
  std::deque<std::vector<std::uint8_t>> stalled;  // frames held by a stalled link
  std::vector<PilTick> ticks;
  int injected = 0, nonfinite = 0, outside = 0;
  double u_max = 0;
  std::string error;      // the first failure of the link
  bool progress = false;  // a progress line on stderr (a terminal)
};

void send_frame(Session& s, const std::uint8_t* payload, std::size_t n) {
  std::uint8_t f[tendon::pil::link::kMaxFrame];
  const std::size_t m = tendon::pil::link::encode_frame(payload, n, f);
  s.qemu->send(f, m);
}

}  // namespace

/// The controller on the target: update() sends the tick's readings and
/// reference and a sync, and returns the target's reply. Copies share the
/// session; preload() runs the host twin instead (preload_twin()).
template <int N>
class RemoteController {
 public:
  using Twin = tendon::pil::Controller<N>;
  using Scalar = float;
  using Input = typename Twin::Input;
  using Reference = typename Twin::Reference;
  using Output = typename Twin::Output;

  RemoteController(Session* s, const Twin* twin) : s_(s), twin_(twin) {}

  // The loop's tick is noexcept: a link failure is kept in the session
  // (the run then stops talking) and thrown after the run.
  tendon::ControlStatus update(const Input& in, const Reference& ref, Output& out) noexcept {
    if (s_->error.empty()) {
      try {
        return exchange(in, ref, out);
      } catch (const std::exception& e) {
        s_->error = e.what();
      }
    }
    out = Output{};
    return tendon::ControlStatus::sensor_fault;
  }

  const typename Twin::Tda& tda() const { return twin_->tda(); }
  const Twin& twin() const { return *twin_; }

 private:
  tendon::ControlStatus exchange(const Input& in, const Reference& ref, Output& out) {
    Session& s = *s_;
    const PilSettings& st = *s.settings;
    const std::uint32_t k = s.tick++;
    if (s.progress && k % 250 == 0)
      std::fprintf(stderr, "\rpil: %.2f of %.2f s simulated on the target", static_cast<double>(k) * 1e-3,
                   s.settings->step.duration);
    tendon::pil::Data d;
    d.n = N;
    d.seq = k;
    d.mode = ref.mode == tendon::ControlMode::stiffness ? 0 : 1;
    for (int i = 0; i < N + 1; ++i) {
      d.tension[i] = in.tension(i);
      d.velocity[i] = in.actuator_velocity(i);
    }
    for (int j = 0; j < N; ++j) {
      d.angle[j] = in.joint_angle(j);
      d.ref[j] = ref.mode == tendon::ControlMode::stiffness ? ref.q_d(j) : ref.tau_d(j);
    }
    std::uint8_t p[tendon::pil::link::kMaxPayload];
    const std::size_t n = encode(d, p);
    std::vector<std::uint8_t> f(tendon::pil::link::kMaxFrame);
    f.resize(tendon::pil::link::encode_frame(p, n, f.data()));
    const std::int64_t since = static_cast<std::int64_t>(k) - s.fault_tick;
    const bool in_window = since >= 0;
    if (in_window && since < st.drop_frames) {
      ++s.injected;  // lost on the wire
    } else if (in_window && since < st.corrupt_frames) {
      ++s.injected;
      std::uint8_t& b = f[f.size() / 2];  // a byte of the payload: the CRC fails, the delimiters stay
      b = static_cast<std::uint8_t>(b ^ 0x20u) != 0 ? static_cast<std::uint8_t>(b ^ 0x20u)
                                                    : static_cast<std::uint8_t>(b ^ 0x40u);
      s.qemu->send(f.data(), f.size());
    } else if (in_window && since < st.stall_ms) {
      ++s.injected;
      s.stalled.push_back(std::move(f));
    } else {
      for (const auto& late : s.stalled) s.qemu->send(late.data(), late.size());
      s.stalled.clear();
      s.qemu->send(f.data(), f.size());
    }
    const std::size_t m = tendon::pil::encode_sync(k, p);
    send_frame(s, p, m);
    s.qemu->receive("a tick's reply");
    tendon::pil::Reply r;
    if (!decode(s.qemu->payload(), s.qemu->length(), r) || r.tick != k || r.n != N)
      throw PilError("pil: the image answered tick " + std::to_string(k) + " with something else");
    for (int i = 0; i < N + 1; ++i) {
      out.u(i) = r.u[i];
      if (!std::isfinite(r.u[i])) {
        ++s.nonfinite;
      } else if (std::abs(static_cast<double>(r.u[i])) > s.u_max) {
        ++s.outside;
      }
    }
    out.tda.alpha = r.alpha;
    out.margin = r.margin;
    s.ticks.push_back({r.link, r.lost, r.status, r.instructions});
    return static_cast<tendon::ControlStatus>(r.status);
  }

  Session* s_;
  const Twin* twin_;
};

template <int N>
const tendon::pil::Controller<N>& preload_twin(const RemoteController<N>& c) {
  return c.twin();
}
template <int N>
tendon::FloorSettings<> floor_of(const RemoteController<N>& c) {
  return tendon::pil::floor_of(c.twin());
}
template <int N>
tendon::TensionLoopSettings<> tension_loop_of(const RemoteController<N>& c) {
  return tendon::pil::tension_loop_of(c.twin());
}
template <int N>
IntegratorFacts stiffness_of(const RemoteController<N>& c) {
  return tendon::pil::stiffness_of(c.twin());
}
// The target follows the arms it was sent.
template <int N, class SetupArms>
tendon::ControlStatus update_at_pose(RemoteController<N>& c, const SetupArms&,
                                     const typename RemoteController<N>::Input& in,
                                     const typename RemoteController<N>::Reference& ref,
                                     typename RemoteController<N>::Output& out) {
  return c.update(in, ref, out);
}

namespace {

static_assert(kMaxArmOrder == tendon::pil::kMaxArmOrder, "the link carries the finger file's polynomials");

// The moment arms' terms 1..kMaxArmOrder the target gets where they change
// with the pose (none where they are constant), in float.
template <int N>
std::vector<tendon::pil::Arms> arms_of(const SetupT<N>& s) {
  std::vector<tendon::pil::Arms> out;
  if (!s.arms) return out;
  for (int t = 1; t <= kMaxArmOrder; ++t) {
    tendon::pil::Arms a;
    a.n = static_cast<std::uint8_t>(N);
    a.term = static_cast<std::uint8_t>(t);
    for (int j = 0; j < N; ++j) {
      for (int i = 0; i < N + 1; ++i)
        a.c[j][i] = static_cast<float>(s.arms->coefficients()[static_cast<std::size_t>(t)](j, i));
      a.q_min[j] = static_cast<float>(s.arms->q_min()(j));
      a.q_max[j] = static_cast<float>(s.arms->q_max()(j));
    }
    out.push_back(a);
  }
  return out;
}

// The configuration the target gets: the setup's law, in float.
template <int N>
tendon::pil::Config config_of(const SetupT<N>& s, Law law, double f_min, double f_max) {
  tendon::pil::Config c;
  c.n = static_cast<std::uint8_t>(N);
  c.law = law == Law::joint_space ? 0 : 1;
  c.arm_order = static_cast<std::uint8_t>(s.arms ? kMaxArmOrder : 0);
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N + 1; ++i) c.r[j][i] = static_cast<float>(s.map.R()(j, i));
  c.f_min = static_cast<float>(f_min);
  c.f_max = static_cast<float>(f_max);
  if (law == Law::joint_space) {
    tendon::pil::pack(s.joint_config, c);
  } else {
    tendon::pil::pack(s.tendon_config, c);
  }
  return c;
}

template <int N>
PilResult run_pil_n(const PilSettings& ps, const StepSettings& st) {
  PilResult res;
  res.settings = ps;
  SetupT<N> s = make_setup<N>(st.finger, st.f_min, st.f_max, st.rule, st.rule_value, st.ideal_sensors);
  if (!st.floor) without_floor(s);
  if (!st.feedforward) without_feedforward(s);
  if (st.integrator) with_integrator(s);
  apply_plant<N>(st.plant, st.finger, s.plant);
  s.plant.sheath_friction.setConstant(st.friction);
  const tendon::pil::Config cfg = config_of<N>(s, st.law, st.f_min, st.f_max);
  const std::vector<tendon::pil::Arms> arms = arms_of<N>(s);
  tendon::pil::ConfigStatus cs = tendon::pil::ConfigStatus::ok;
  std::uint8_t detail = 0;
  const auto twin = tendon::pil::Controller<N>::create(cfg, cs, detail, arms.empty() ? nullptr : arms.data());
  if (!twin)
    throw Error(std::string("pil: the controller's configuration in float was refused: ") + tendon::pil::to_string(cs) +
                " (code " + std::to_string(detail) + ")");
  const LawGain gain = st.law == Law::joint_space ? joint_space_gain(Eigen::VectorXd(s.joint_config.gains.kp))
                                                  : tendon_space_gain(s.tendon_config.gains.kp);
  const double kp_internal = st.law == Law::joint_space ? s.joint_config.gains.kp_internal : 0.0;
  LoopModel model = s.model;
  if (st.law == Law::tendon_space) model.kd = s.tendon_config.gains.kd;
  // The host's run in float: the same controller on the same numbers.
  res.host = experiments_detail::step_with<N>(st, s, *twin, gain, kp_internal, model);

  const auto t0 = std::chrono::steady_clock::now();
  Qemu qemu(ps.qemu, ps.image, ps.timeout);
  Session session;
  session.qemu = &qemu;
  session.settings = &ps;
  session.progress = isatty(2) != 0;
  session.u_max = static_cast<double>(
      static_cast<float>(st.law == Law::joint_space ? s.joint_config.safety.u_max : s.tendon_config.safety.u_max));
  session.fault_tick = static_cast<std::int64_t>(std::llround(ps.fault_at * st.rate_hz));
  {
    std::uint8_t p[tendon::pil::link::kMaxPayload];
    for (const tendon::pil::Arms& a : arms) send_frame(session, p, encode(a, p));  // before their configuration
    const std::size_t n = encode(cfg, p);
    send_frame(session, p, n);
    qemu.receive("the answer to the configuration");
    tendon::pil::Ready ready;
    if (!decode(qemu.payload(), qemu.length(), ready))
      throw PilError("pil: the image did not answer the configuration as fw_pil does");
    if (ready.status != tendon::pil::ConfigStatus::ok)
      throw PilError(std::string("pil: the image refused the configuration: ") + tendon::pil::to_string(ready.status) +
                     " (code " + std::to_string(ready.detail) + ")");
    res.lost_ticks_before_hold = ready.lost_limit;
  }
  RemoteController<N> remote(&session, &*twin);
  res.pil = experiments_detail::step_with<N>(st, s, remote, gain, kp_internal, model);
  if (session.progress) std::fprintf(stderr, "\r%60s\r", "");
  if (!session.error.empty()) throw PilError(session.error);
  {
    std::uint8_t p[tendon::pil::link::kMaxPayload];
    send_frame(session, p, tendon::pil::encode_quit(p));
    qemu.receive("the end report");
    if (!decode(qemu.payload(), qemu.length(), res.end)) throw PilError("pil: the image's end report did not decode");
  }
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  res.ticks = std::move(session.ticks);
  res.frames_lost_injected = session.injected;
  res.nonfinite_commands = session.nonfinite;
  res.commands_outside_limits = session.outside;
  res.u_max = session.u_max;
  return res;
}

}  // namespace

PilResult run_pil(const PilSettings& settings) {
  PilSettings ps = settings;
  StepSettings& st = ps.step;
  const FingerSpec& f = st.finger;
  const int n = f.n();
  if (ps.image.empty()) {
    ps.image = "build/firmware-m4/tests/firmware/pil/fw_pil.elf";
    if (access(ps.image.c_str(), R_OK) != 0)
      throw Error("pil: no --image given and no " + ps.image +
                  " here: build it with cmake --workflow --preset firmware-m4 (from the source folder), or pass "
                  "--image FILE");
  }
  {
    std::ifstream img(ps.image, std::ios::binary);
    char magic[4] = {};
    if (!img) throw Error("pil: --image " + ps.image + ": cannot open it");
    img.read(magic, 4);
    if (!img || std::memcmp(magic,
                            "\x7f"
                            "ELF",
                            4) != 0)
      throw Error("pil: --image " + ps.image + ": not an ELF file (expected the fw_pil image)");
  }
  if (n > tendon::pil::kMaxJoints)
    throw Error("pil: '" + f.name + "' has " + std::to_string(n) + " joints; fw_pil runs fingers of 1 to " +
                std::to_string(tendon::pil::kMaxJoints));
  if (st.rate_hz != 1000.0) throw Error("pil: the link runs at 1 kHz");
  if (st.realtime) throw Error("pil: runs in simulated time (lockstep); --realtime does not apply");
  resolve_step_settings(st, "pil");
  signal(SIGPIPE, SIG_IGN);  // a QEMU that dies shows as a failed write, not a signal
  PilResult r = with_joints(n, [&](auto k) -> PilResult {
    constexpr int kN = decltype(k)::value;
    if constexpr (kN <= tendon::pil::kMaxJoints && kExperimentJoints[kN]) {
      return run_pil_n<kN>(ps, st);
    } else {
      throw Error("pil: this build compiles the step for " + std::string(kExperimentJointList) +
                  " joints only (CMake option TENDON_EXPERIMENT_JOINTS)");
    }
  });
  // The trace against the host's, tick by tick.
  const std::size_t rows = std::min(r.pil.rows.size(), r.host.rows.size());
  for (std::size_t k = 0; k < rows; ++k) {
    const StepRow& a = r.pil.rows[k];
    const StepRow& b = r.host.rows[k];
    // Written so that a NaN sticks (std::max would drop it).
    auto most = [](double& m, double d) {
      if (!(d <= m)) m = d;
    };
    for (Eigen::Index j = 0; j < a.q.size(); ++j) most(r.max_angle_diff_deg, std::abs(a.q(j) - b.q(j)) * 180.0 / M_PI);
    for (Eigen::Index i = 0; i < a.f.size(); ++i) {
      most(r.max_tension_diff_N, std::abs(a.f(i) - b.f(i)));
      most(r.max_command_diff_V, std::abs(a.u(i) - b.u(i)));
    }
  }
  std::vector<double> counts;
  for (const PilTick& t : r.ticks)
    if (t.instructions > 0) counts.push_back(t.instructions);
  auto q = [&](double p) { return static_cast<std::uint32_t>(tendon::sim::detail::quantile(counts, p)); };
  r.instructions_max = q(1.0);
  r.instructions_p99 = q(0.99);
  r.instructions_p50 = q(0.5);
  // Recovered: the last 100 ticks ran fresh, and the finger ended within
  // 0.1 deg of the host's run.
  bool fresh_end = r.ticks.size() >= 100;
  for (std::size_t k = r.ticks.size() >= 100 ? r.ticks.size() - 100 : 0; k < r.ticks.size(); ++k)
    fresh_end = fresh_end && r.ticks[k].link == LinkState::fresh;
  const double end_diff =
      rows > 0 ? (r.pil.rows[rows - 1].q - r.host.rows[rows - 1].q).cwiseAbs().maxCoeff() * 180.0 / M_PI : 1e300;
  r.recovered = fresh_end && end_diff <= 0.1;
  return r;
}

void write_pil_ticks_csv(const PilResult& r, const std::string& path) {
  CsvWriter csv(path, 9);
  csv.row("tick", "link", "lost", "status", "instructions");
  for (std::size_t k = 0; k < r.ticks.size(); ++k) {
    const PilTick& t = r.ticks[k];
    csv.row(static_cast<int>(k), static_cast<int>(t.link), static_cast<int>(t.lost), t.status,
            static_cast<int>(t.instructions));
  }
}

}  // namespace tendon::experiments
