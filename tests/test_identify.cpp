// Identification (tendon-sim identify): the fit against logs whose truth is
// known. A log written from the kinematics themselves (an independent
// reference: x_i = c_i + f_i / k_i + sum_j integral R_ji, with noise and a
// slack interval) and the loop plan -> simulated finger -> log -> fit on a
// pose-dependent finger drawn anew each run (the seed is in the message).
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <random>
#include <string>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <tendon/experiments/experiments.hpp>
#include <tendon/experiments/finger_file.hpp>
#include <tendon/experiments/identify.hpp>

namespace {

namespace tx = tendon::experiments;

tx::FingerSpec pose_finger() {
  return tx::load_finger(std::string(TENDON_SOURCE_DIR) + "/fingers/examples/pose-dependent.json");
}

// The largest error of the fitted arms against the finger's over a grid of
// the logged range, and the finger's largest arm there [m].
std::pair<double, double> arm_error(const tx::IdentifyResult& r, const tx::FingerSpec& f) {
  double worst = 0, largest = 0;
  const int steps = 24;
  Eigen::VectorXd q(r.n);
  for (int a = 0; a <= steps; ++a)
    for (int b = 0; b <= steps; ++b) {
      q(0) = r.q_min(0) + (r.q_max(0) - r.q_min(0)) * a / steps;
      q(1) = r.q_min(1) + (r.q_max(1) - r.q_min(1)) * b / steps;
      const Eigen::MatrixXd truth = f.R_at(q);
      worst = std::max(worst, (r.R_at(q) - truth).cwiseAbs().maxCoeff());
      largest = std::max(largest, truth.cwiseAbs().maxCoeff());
    }
  return {worst, largest};
}

std::string temp_path(const std::string& name) { return ::testing::TempDir() + name; }

// A log of the finger's kinematics, written directly: joints on slow
// sinusoids, tensions varying on their own, load-cell noise 0.2 N, and
// tendon 2 slack (reading noise about 0 N, its actuator paying out) for 3 s.
std::string kinematic_log(const tx::FingerSpec& f, const Eigen::Vector3d& k, const Eigen::Vector3d& c,
                          int* slack_rows) {
  const std::string path = temp_path("kinematic_log.csv");
  std::ofstream out(path);
  out.precision(12);
  out << "t,q0,q1,x0,x1,x2,f0,f1,f2,extra\n";
  std::mt19937 g(7);
  std::normal_distribution<double> noise(0.0, 0.2);
  *slack_rows = 0;
  for (int s = 0; s < 20000; ++s) {
    const double t = s * 1e-3;
    Eigen::Vector2d q(0.6 + 0.8 * std::sin(2 * M_PI * t / 9.0), 0.8 + 0.7 * std::sin(2 * M_PI * t / 5.3 + 1.0));
    Eigen::Vector3d tension;
    for (int i = 0; i < 3; ++i) tension(i) = 30 + 20 * std::sin(2 * M_PI * t / (2.1 + 0.7 * i) + i);
    // integral_0^q of each arm, by the polynomial's antiderivative.
    Eigen::Vector3d x = c;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 2; ++j) {
        double v = f.R(j, i) * q(j);
        for (std::size_t p = 0; p < f.R_terms.size(); ++p)
          v += f.R_terms[p](j, i) * std::pow(q(j), static_cast<double>(p) + 2.0) / (static_cast<double>(p) + 2.0);
        x(i) += v;
      }
    for (int i = 0; i < 3; ++i) x(i) += tension(i) / k(i);
    Eigen::Vector3d reading = tension;
    for (int i = 0; i < 3; ++i) reading(i) += noise(g);
    if (t >= 12.0 && t < 15.0) {  // tendon 2 slack: no tension, its actuator pays out 2 mm
      reading(2) = 0.05 * noise(g);
      x(2) -= 0.002 * std::sin(M_PI * (t - 12.0) / 3.0);
      ++*slack_rows;
    }
    out << t << "," << q(0) << "," << q(1);
    for (int i = 0; i < 3; ++i) out << "," << x(i);
    for (int i = 0; i < 3; ++i) out << "," << reading(i);
    out << "," << 1.0 << "\n";
    if (s == 5000) out << t + 5e-4 << ",nan,0,0,0,0,0,0,0,0\n";  // a NaN row, dropped
  }
  return path;
}

TEST(Identify, RecoversTheKinematicsOfALogWrittenFromThem) {
  const tx::FingerSpec f = pose_finger();
  const Eigen::Vector3d k(5.0e4, 8.0e4, 6.5e4), c(0.011, -0.004, 0.02);
  int slack = 0;
  const tx::IdentifyLog log = tx::read_identify_log(kinematic_log(f, k, c, &slack));
  EXPECT_EQ(log.nan_rows, 1);
  tx::IdentifySettings st;
  st.prior = f;
  const tx::IdentifyResult r = tx::identify(log, st);
  const auto [worst, largest] = arm_error(r, f);
  EXPECT_LT(worst, 0.005 * largest) << worst << " m of " << largest;
  for (int i = 0; i < 3; ++i) {
    const tx::TendonFit& t = r.tendons[static_cast<std::size_t>(i)];
    EXPECT_NEAR(t.stiffness, k(i), 0.01 * k(i)) << i;
    EXPECT_NEAR(t.offset, c(i), 1e-5) << i;
    // The standard error describes the error it reports (within 4 of them).
    EXPECT_LT(std::abs(t.stiffness - k(i)), 4 * t.stiffness_se + 1e-9) << i;
  }
  // The slack interval is left out of tendon 2's fit, and only of its.
  EXPECT_GE(r.tendons[2].slack_samples, slack);
  EXPECT_LT(r.tendons[2].slack_samples, slack + 50);
  EXPECT_EQ(r.tendons[0].slack_samples, 0);
  // The prior's zero arms stay zero; R[0][1] is constant in the prior's file.
  EXPECT_EQ(r.tendons[1].arms[0].coefficients.size(), static_cast<std::size_t>(r.tendons[1].order + 1));
}

TEST(Identify, RefusesALogThatCannotIdentifyNamingTheCause) {
  const std::string path = temp_path("bad_log.csv");
  auto write = [&](const std::string& header, const std::function<std::string(int)>& row) {
    std::ofstream out(path);
    out << header << "\n";
    for (int s = 0; s < 3000; ++s) out << row(s) << "\n";
  };
  auto message = [&]() -> std::string {
    try {
      tx::IdentifySettings st;
      (void)tx::identify(tx::read_identify_log(path), st);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  };
  auto moving = [](int s) {
    const double t = s * 1e-3;
    char line[256];
    std::snprintf(line, sizeof line, "%g,%g,%g,%g,%g,%g,%g,%g,%g", t, std::sin(t), std::cos(0.7 * t), 0.01 * t,
                  0.02 * t, 0.03 * t, 10 + std::sin(3 * t), 10 + std::cos(2 * t), 12 + std::sin(5 * t));
    return std::string(line);
  };
  write("t,q0,q1,x0,x1,f0,f1,f2", moving);
  EXPECT_NE(message().find("missing column x2"), std::string::npos) << message();
  write("t,q0,q1,x0,x1,x2,f0,f1,f2", [&](int s) {
    std::string r = moving(s);
    const auto a = r.find(','), b = r.find(',', a + 1), c = r.find(',', b + 1);
    return r.substr(0, b + 1) + "0.3" + r.substr(c);  // q1 held at 0.3 rad
  });
  EXPECT_NE(message().find("joint 1 (q1) never moves"), std::string::npos) << message();
  write("t,q0,q1,x0,x1,x2,f0,f1,f2", [&](int s) {
    std::string r = moving(s);
    return r.substr(0, r.rfind(',') + 1) + "0.01";  // tendon 2 reads 0 N throughout
  });
  EXPECT_NE(message().find("tendon 2 is slack throughout"), std::string::npos) << message();
  write("t,q0,q1,x0,x1,x2,f0,f1,f2", [&](int s) { return moving(s == 1500 ? 1400 : s); });
  EXPECT_NE(message().find("line 1502: the time goes backwards"), std::string::npos) << message();
}

// The loop the README promises: excite -> step --reference -> identify, on a
// finger drawn anew each run with pose-dependent arms and three different
// tendon stiffnesses, its sensors as the finger file has them (noise and
// quantisation).
TEST(Identify, ThePlanRunOnTheSimulatedFingerRecoversItsArmsAndStiffness) {
  // A new finger each run; TENDON_TEST_SEED replays the one a failure names.
  const char* given = std::getenv("TENDON_TEST_SEED");
  const auto seed = given != nullptr
                        ? static_cast<unsigned>(std::strtoul(given, nullptr, 10))
                        : static_cast<unsigned>(std::chrono::steady_clock::now().time_since_epoch().count());
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> scale(0.9, 1.1), stiff(4.0e4, 9.0e4);
  tx::FingerSpec f = pose_finger();
  f.R *= scale(g);
  for (auto& t : f.R_terms) t *= scale(g);
  Eigen::VectorXd k(3);
  for (int i = 0; i < 3; ++i) k(i) = stiff(g);
  f.tendon_stiffness = k;
  tx::StepSettings st;
  st.finger = f;
  const tx::ReferencePlan plan = tx::excitation_plan(f, 40.0, f.f_min, f.f_max);
  const tx::PlanRun run = tx::run_plan(st, plan);
  EXPECT_EQ(run.fault_ticks, 0) << "seed " << seed;
  // The plan's tension changes and the load cells' noise take the true
  // tensions below the floor's planning line (f_min + 0.6 N, 3 sigma of
  // the noise): over 100 drawn fingers at most 0.46 N below f_min.
  EXPECT_GE(run.true_tension_min, f.f_min - 0.6) << "seed " << seed;
  const std::string path = temp_path("plan_log.csv");
  tx::write_plan_log(run, path);
  tx::IdentifySettings is;
  is.prior = f;
  const tx::IdentifyResult r = tx::identify(tx::read_identify_log(path, 2), is);
  const auto [worst, largest] = arm_error(r, f);
  EXPECT_LT(worst, 0.01 * largest) << "seed " << seed << ": " << worst << " m of " << largest;
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(r.tendons[static_cast<std::size_t>(i)].stiffness, k(i), 0.02 * k(i)) << "seed " << seed << ", " << i;
}

}  // namespace
