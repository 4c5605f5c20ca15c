// tendon-sim identify: a finger's moment arms, tendon stiffnesses and
// offsets (and, with voltages, its actuators) fitted from its own log, and
// the finger file every command runs (docs/identify.md).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "plot.hpp"
#include "tendon/experiments/csv.hpp"
#include "tendon/experiments/finger_file.hpp"
#include "tendon/experiments/identify.hpp"

namespace tendon_cli {

namespace {

struct IdentifyArgs {
  std::string log, prior, out, plot;
  int order = kMaxArmOrder;
  double slack_below = -1;
  bool json = false, force = false;
};

std::string figure(double v, const char* f = "%.4g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// An entry of R as a finger file holds it: 0, a number, or the coefficients.
nlohmann::json entry(const ArmFit& a) {
  if (a.coefficients.empty()) return 0.0;
  if (a.coefficients.size() == 1) return a.coefficients.front();
  return a.coefficients;
}

nlohmann::json fit_json(const IdentifyResult& r, const std::vector<std::string>& joints) {
  nlohmann::json j;
  j["joints"] = joints;
  j["samples"] = r.samples;
  j["nan_rows"] = r.nan_rows;
  j["slack_below"] = r.slack_below;
  std::vector<double> lo, hi;
  for (int k = 0; k < r.n; ++k) {
    lo.push_back(r.q_min(k) * 180.0 / M_PI);
    hi.push_back(r.q_max(k) * 180.0 / M_PI);
  }
  j["logged_range_deg"] = {{"min", lo}, {"max", hi}};
  nlohmann::json R = nlohmann::json::array();
  for (int jt = 0; jt < r.n; ++jt) {
    nlohmann::json rowj = nlohmann::json::array();
    for (const TendonFit& t : r.tendons) rowj.push_back(entry(t.arms[static_cast<std::size_t>(jt)]));
    R.push_back(rowj);
  }
  j["R"] = R;
  std::vector<double> k;
  for (const TendonFit& t : r.tendons) k.push_back(t.stiffness);
  j["tendon_stiffness"] = k;
  nlohmann::json tendons = nlohmann::json::array();
  for (std::size_t i = 0; i < r.tendons.size(); ++i) {
    const TendonFit& t = r.tendons[i];
    nlohmann::json tj;
    tj["stiffness"] = t.stiffness;
    tj["stiffness_se"] = t.stiffness_se;
    tj["offset"] = t.offset;
    tj["offset_se"] = t.offset_se;
    tj["order"] = t.order;
    tj["held_out_rms"] = t.held_out_rms;
    tj["residual_rms"] = t.residual_rms;
    tj["condition"] = t.condition;
    tj["samples"] = t.samples;
    tj["slack_samples"] = t.slack_samples;
    nlohmann::json se = nlohmann::json::array();
    for (const ArmFit& a : t.arms) se.push_back(a.standard_error);
    tj["R_se"] = se;
    if (t.actuator_fitted) {
      tj["stall_voltage"] = t.stall_voltage;
      tj["stall_voltage_se"] = t.stall_voltage_se;
      tj["dc_gain"] = t.dc_gain;
      tj["dc_gain_se"] = t.dc_gain_se;
    }
    tendons.push_back(tj);
  }
  j["tendons"] = tendons;
  j["units"] = {{"R", "m (coefficients of q^0, q^1, ... in rad)"},
                {"stiffness", "N/m"},
                {"offset", "m"},
                {"residual_rms", "m"},
                {"held_out_rms", "m"},
                {"stall_voltage", "V/N"},
                {"dc_gain", "m/(s·V)"},
                {"slack_below", "N"}};
  return j;
}

// The fitted finger file: the prior file's keys with R and the tendons'
// stiffness replaced, else a file of the fit alone (R2's defaults for the rest).
nlohmann::json fitted_file(const IdentifyResult& r, const IdentifyArgs& a, const IdentifySettings& st,
                           const std::vector<std::string>& joints, const nlohmann::json& fit) {
  nlohmann::json file;
  if (!a.prior.empty() && is_finger_file(a.prior)) {
    std::ifstream in(a.prior);
    std::stringstream text;
    text << in.rdbuf();
    file = nlohmann::json::parse(text.str(), nullptr, true, true);
    file["name"] = st.prior->name + "-identified";
  } else {
    file["name"] = (a.prior.empty() ? std::string("finger") : a.prior) + "-identified";
    file["joints"] = joints;
    // The joint range of a fit without a prior file: the range it was fitted over.
    std::vector<double> lo, hi;
    for (int k = 0; k < r.n; ++k) {
      lo.push_back(r.q_min(k) * 180.0 / M_PI);
      hi.push_back(r.q_max(k) * 180.0 / M_PI);
    }
    file["finger"]["q_min_deg"] = lo;
    file["finger"]["q_max_deg"] = hi;
  }
  file["R"] = fit["R"];
  file["tendons"]["stiffness"] = fit["tendon_stiffness"];
  return file;
}

// --plot DIR: the fitted arms over the logged range with their 2-sigma
// bands (and the prior's), and each tendon's residual over the log.
void write_plots(const IdentifyResult& r, const IdentifyLog& log, const IdentifySettings& st,
                 const std::vector<std::string>& joints, const std::string& dir) {
  std::filesystem::create_directories(dir);
  const int m = r.n + 1;
  {
    CsvWriter csv(dir + "/identify_arms.csv", 9);
    std::vector<std::string> head{"joint", "q_deg"};
    for (int i = 0; i < m; ++i)
      for (const char* k : {"fit", "se", "prior"}) head.push_back(std::string(k) + std::to_string(i));
    csv.row(head);
    for (int j = 0; j < r.n; ++j)
      for (int s = 0; s <= 60; ++s) {
        const double q = r.q_min(j) + (r.q_max(j) - r.q_min(j)) * s / 60.0;
        std::vector<double> v{static_cast<double>(j), q * 180.0 / M_PI};
        Eigen::VectorXd qv = Eigen::VectorXd::Zero(r.n);
        qv(j) = q;
        const Eigen::MatrixXd prior = st.prior ? st.prior->R_at(qv) : Eigen::MatrixXd();
        for (int i = 0; i < m; ++i) {
          const ArmFit& arm = r.tendons[static_cast<std::size_t>(i)].arms[static_cast<std::size_t>(j)];
          v.push_back(arm.value(q));
          v.push_back(arm.std_error(q));
          v.push_back(st.prior ? prior(j, i) : std::nan(""));
        }
        csv.row(Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
      }
  }
  {
    CsvWriter csv(dir + "/identify_residuals.csv", 9);
    csv.row("t", indexed("r", m));
    const Eigen::Index step = std::max<Eigen::Index>(1, log.t.size() / 20000);  // at most 20000 rows
    for (Eigen::Index k = 0; k < log.t.size(); k += step) {
      Eigen::VectorXd v(m);
      for (int i = 0; i < m; ++i) v(i) = r.tendons[static_cast<std::size_t>(i)].residual(k);
      csv.row(log.t(k), v);
    }
  }
  std::string names;
  for (const std::string& j : joints) names += (names.empty() ? "" : ",") + j;
  if (plot({"identify", dir + "/identify_arms.csv", dir + "/identify_residuals.csv", dir, names, log.source}))
    std::cerr << "identify: wrote " << dir << "/identify_arms.png, identify_residuals.png (and their CSVs)\n";
}

int run_identify(const IdentifyArgs& a) {
  IdentifySettings st;
  st.max_order = a.order;
  st.slack_below = a.slack_below;
  int n = -1;
  std::vector<std::string> joints;
  if (!a.prior.empty()) {
    st.prior = finger_of(a.prior);
    n = st.prior->n();
    joints = st.prior->joints;
  }
  const IdentifyLog log = read_identify_log(a.log, n);
  if (joints.empty()) joints = log.joints;
  const IdentifyResult r = identify(log, st);
  const nlohmann::json fit = fit_json(r, joints);
  if (!a.out.empty()) {
    const nlohmann::json file = fitted_file(r, a, st, joints, fit);
    const std::string text = "// Identified by tendon-sim identify from " + a.log + "\n" + file.dump(2) + "\n";
    // The file must load as it is written; checked before it is.
    (void)parse_finger(text, a.out, &builtin_finger());
    write_new_file(a.out, text, a.force);
  }
  if (!a.plot.empty()) write_plots(r, log, st, joints, a.plot);
  if (a.json) {
    std::cout << fit.dump(2) << "\n";
  } else {
    std::cout << "identify: " << a.log << ", " << r.samples << " samples (" << r.nan_rows
              << " rows with NaN dropped), slack below " << figure(r.slack_below) << " N\n";
    for (std::size_t i = 0; i < r.tendons.size(); ++i) {
      const TendonFit& t = r.tendons[i];
      std::cout << "tendon " << i << ": stiffness " << figure(t.stiffness, "%.5g") << " +- " << figure(t.stiffness_se)
                << " N/m, offset " << figure(t.offset * 1e3) << " mm, order " << t.order << ", residual "
                << figure(t.residual_rms * 1e6) << " um rms, condition " << figure(t.condition, "%.3g") << ", "
                << t.samples << " samples (" << t.slack_samples << " slack left out)\n";
      for (int j = 0; j < r.n; ++j) {
        const ArmFit& arm = t.arms[static_cast<std::size_t>(j)];
        std::cout << "  R[" << joints[static_cast<std::size_t>(j)] << "] ";
        if (arm.coefficients.empty()) {
          std::cout << (arm.zero_in_prior ? "0 (as the prior)" : "0 (not told from zero)") << "\n";
          continue;
        }
        for (std::size_t p = 0; p < arm.coefficients.size(); ++p)
          std::cout << (p ? "  " : "") << figure(arm.coefficients[p], "%.5g") << " +- "
                    << figure(arm.standard_error[p], "%.2g") << (p ? " q^" + std::to_string(p) : "");
        std::cout << " m\n";
      }
      if (t.actuator_fitted)
        std::cout << "  actuator: stall voltage " << figure(t.stall_voltage, "%.5g") << " +- "
                  << figure(t.stall_voltage_se) << " V/N, G(0) " << figure(t.dc_gain, "%.5g") << " +- "
                  << figure(t.dc_gain_se) << " m/(s·V)\n";
    }
  }
  if (!a.out.empty()) std::cerr << "identify: wrote " << a.out << "\n";
  return 0;
}

}  // namespace

void add_excite_command(CLI::App& app, int& exit_code) {
  struct Args {
    std::string finger = "r2-index", out;
    double duration = 60.0;
    bool force = false;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand(
      "excite",
      "Write a reference plan for identification: every joint swept over its range on its own slow sinusoid while "
      "the internal tension rises and falls on another, within the limits; run it with step --reference PLAN.csv "
      "--csv LOG.csv, fit it with identify --log LOG.csv");
  cmd->add_option("--finger", a->finger, "The finger (a name or a file): its joint range and tension limits")
      ->capture_default_str();
  cmd->add_option("--duration", a->duration, "Length of the plan [s]")
      ->check(CLI::Range(10.0, 3600.0))
      ->capture_default_str();
  cmd->add_option("--out", a->out, "The plan's CSV: t, q0..q{n-1} [rad], tension [N]")->required();
  cmd->add_flag("--force", a->force, "Overwrite the --out file");
  cmd->callback([a, &exit_code] {
    const FingerSpec f = finger_of(a->finger);
    refuse_overwrite(a->out, a->force);
    const ReferencePlan plan = excitation_plan(f, a->duration, f.f_min, f.f_max);
    write_plan(plan, a->out);
    std::cerr << "excite: wrote " << a->out << " (" << plan.t.size() << " samples over " << a->duration
              << " s; internal tension up to " << figure(plan.tension.maxCoeff()) << " N)\n";
    exit_code = 0;
  });
}

void add_identify_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<IdentifyArgs>();
  auto* cmd = app.add_subcommand(
      "identify",
      "Fit a finger's moment arms (polynomials in the joint angles), tendon stiffnesses and offsets, and with "
      "voltages its actuators, from its own log; write the finger file every command runs (docs/identify.md)");
  cmd->add_option("--log", args->log,
                  "The log: CSV with a header t, q0..q{n-1} [rad], x0..x{n} (actuator travel [m]), f0..f{n} (load "
                  "cells [N]), optionally u0..u{n} [V]; other columns are ignored (every experiment's --csv is one)")
      ->required();
  cmd->add_option("--finger", args->prior,
                  "The finger the log is of (a name or a file): its zero moment arms stay zero, its joint names and "
                  "its other keys go into the fitted file");
  cmd->add_option("--order", args->order, "Highest power of q_j tried per moment arm (chosen by held-out error)")
      ->check(CLI::Range(0, kMaxArmOrder))
      ->capture_default_str();
  cmd->add_option("--slack-below", args->slack_below,
                  "A sample whose load cell reads below this is slack for that tendon and left out [N] (default: "
                  "0.5 N, or 5 times the noise of the log's lowest readings)");
  cmd->add_option("--out", args->out, "Write the fitted finger file here (not overwritten without --force)");
  cmd->add_flag("--force", args->force, "Overwrite the --out file");
  cmd->add_flag("--json", args->json, "Print the fit as one JSON object");
  cmd->add_option("--plot", args->plot,
                  "Folder for identify_arms.png (the fitted moment arms over the logged range, 2-sigma bands, the "
                  "prior's dashed) and identify_residuals.png");
  cmd->callback([args, &exit_code] { exit_code = run_identify(*args); });
}

}  // namespace tendon_cli
