#include "tendon/experiments/identify.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include <Eigen/Dense>

#include "tendon/experiments/csv.hpp"
#include "tendon/experiments/error.hpp"

namespace tendon::experiments {

namespace {

constexpr double kDegree = M_PI / 180.0;

// A field as a number; NaN for an empty or non-numeric one.
double number(const std::string& s) {
  if (s.empty()) return std::numeric_limits<double>::quiet_NaN();
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0') return std::numeric_limits<double>::quiet_NaN();
  return v;
}

// The columns prefix0, prefix1, ... present in the header, in order.
int count_columns(const std::map<std::string, int>& at, const std::string& prefix) {
  int k = 0;
  while (at.count(prefix + std::to_string(k)) != 0) ++k;
  return k;
}

// Least squares A beta = y by a column-scaled QR: beta, the covariance
// sigma^2 (A^T A)^-1, the residual rms and the condition of the scaled A.
struct Lsq {
  Eigen::VectorXd beta, se;
  Eigen::MatrixXd covariance;
  double rms = 0, condition = 0;
  bool ok = false;
};

Lsq solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& y) {
  Lsq out;
  const Eigen::Index m = A.rows(), p = A.cols();
  if (m <= p) return out;
  Eigen::VectorXd scale = A.colwise().norm().transpose();
  for (Eigen::Index c = 0; c < p; ++c)
    if (!(scale(c) > 0)) return out;
  const Eigen::MatrixXd As = A * scale.cwiseInverse().asDiagonal();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(As, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd s = svd.singularValues();
  // Plain loops: g++ 12 sees a null data pointer in Eigen's reductions of a vector that may be empty.
  double largest = 0, smallest = std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 0; k < s.size(); ++k) {
    largest = std::max(largest, s[k]);
    smallest = std::min(smallest, s[k]);
  }
  if (!(smallest > 1e-12 * largest)) return out;
  out.condition = largest / smallest;
  const Eigen::VectorXd bs = svd.solve(y);
  out.beta = bs.cwiseQuotient(scale);
  const Eigen::VectorXd r = y - A * out.beta;
  const double sigma2 = r.squaredNorm() / static_cast<double>(m - p);
  out.rms = std::sqrt(r.squaredNorm() / static_cast<double>(m));
  // (As^T As)^-1 = V S^-2 V^T.
  const Eigen::MatrixXd V = svd.matrixV();
  const Eigen::MatrixXd Vs = V * s.cwiseInverse().asDiagonal();
  const Eigen::VectorXd inverse_scale = scale.cwiseInverse();
  out.covariance = sigma2 * (inverse_scale.asDiagonal() * (Vs * Vs.transpose()) * inverse_scale.asDiagonal());
  out.se = out.covariance.diagonal().cwiseSqrt();
  out.ok = true;
  return out;
}

// Which moment arms a tendon's fit carries, and at which order.
struct Terms {
  int n = 0;
  int order = 0;
  std::vector<bool> active;  // per joint
  int columns() const {
    int c = 2;  // offset, compliance
    for (bool a : active) c += a ? order + 1 : 0;
    return c;
  }
};

// The regression rows of tendon i over `rows`: [1, f_i, q_j^{p+1}/(p+1) ...].
Eigen::MatrixXd design(const IdentifyLog& log, int i, const std::vector<int>& rows, const Terms& terms) {
  Eigen::MatrixXd A(static_cast<Eigen::Index>(rows.size()), terms.columns());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const int s = rows[k];
    const auto r = static_cast<Eigen::Index>(k);
    A(r, 0) = 1.0;
    A(r, 1) = log.f(s, i);
    Eigen::Index c = 2;
    for (int j = 0; j < terms.n; ++j) {
      if (!terms.active[static_cast<std::size_t>(j)]) continue;
      const double q = log.q(s, j);
      double power = q;
      for (int p = 0; p <= terms.order; ++p) {
        A(r, c++) = power / (p + 1);
        power *= q;
      }
    }
  }
  return A;
}

Eigen::VectorXd column(const Eigen::MatrixXd& m, int c, const std::vector<int>& rows) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t k = 0; k < rows.size(); ++k) v(static_cast<Eigen::Index>(k)) = m(rows[k], c);
  return v;
}

// The held-out rms of a fit on every other block of 200 samples, tested on the rest.
double held_out(const IdentifyLog& log, int i, const std::vector<int>& rows, const Terms& terms) {
  std::vector<int> train, test;
  for (std::size_t k = 0; k < rows.size(); ++k) ((k / 200) % 2 == 0 ? train : test).push_back(rows[k]);
  const Lsq fit = solve(design(log, i, train, terms), column(log.x, i, train));
  if (!fit.ok || test.empty()) return std::numeric_limits<double>::infinity();
  const Eigen::VectorXd r = column(log.x, i, test) - design(log, i, test, terms) * fit.beta;
  return std::sqrt(r.squaredNorm() / static_cast<double>(r.size()));
}

}  // namespace

IdentifyLog read_identify_log(const std::string& path, int n) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot read the log");
  std::string line;
  if (!std::getline(in, line)) throw Error(path + ": empty (a CSV log with a header: t, q0.., x0.., f0..)");
  const std::vector<std::string> header = split_csv_line(line);
  std::map<std::string, int> at;
  for (std::size_t c = 0; c < header.size(); ++c) at[header[c]] = static_cast<int>(c);
  if (at.count("t") == 0) throw Error(path + ": no column t (time [s]) in the header");
  const int nq = count_columns(at, "q");
  if (nq == 0) throw Error(path + ": no column q0 (joint angle [rad]) in the header");
  if (n < 0) n = nq;
  if (nq != n)
    throw Error(path + ": " + std::to_string(nq) + " joint-angle columns q0.. for a finger of " + std::to_string(n) +
                " joints (missing q" + std::to_string(std::min(nq, n)) + ")");
  for (const char* prefix : {"x", "f"}) {
    const int c = count_columns(at, prefix);
    if (c != n + 1)
      throw Error(path + ": " +
                  (c < n + 1 ? "missing column " + std::string(prefix) + std::to_string(c)
                             : "column " + std::string(prefix) + std::to_string(n + 1) + " beyond the " +
                                   std::to_string(n + 1) + " tendons") +
                  " (" + (prefix[0] == 'x' ? "actuator travel [m]" : "tension [N]") + ", one per tendon)");
  }
  const int nu = count_columns(at, "u");
  if (nu != 0 && nu != n + 1)
    throw Error(path + ": missing column u" + std::to_string(nu) + " (motor voltage [V]: all of u0..u" +
                std::to_string(n) + " or none)");
  IdentifyLog log;
  log.source = path;
  for (int j = 0; j < n; ++j) log.joints.push_back("q" + std::to_string(j));
  std::vector<double> t;
  std::vector<std::vector<double>> rows;
  const int width = 1 + n + 2 * (n + 1) + (nu > 0 ? n + 1 : 0);
  int line_no = 1;
  double last_t = -std::numeric_limits<double>::infinity();
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    ++log.rows_read;
    const std::vector<std::string> cells = split_csv_line(line);
    auto value = [&](const std::string& name) {
      const int c = at[name];
      return c < static_cast<int>(cells.size()) ? number(cells[static_cast<std::size_t>(c)])
                                                : std::numeric_limits<double>::quiet_NaN();
    };
    std::vector<double> v;
    v.reserve(static_cast<std::size_t>(width));
    v.push_back(value("t"));
    for (int j = 0; j < n; ++j) v.push_back(value("q" + std::to_string(j)));
    for (const char* prefix : {"x", "f", "u"}) {
      if (prefix[0] == 'u' && nu == 0) continue;
      for (int i = 0; i < n + 1; ++i) v.push_back(value(prefix + std::to_string(i)));
    }
    bool finite = true;
    for (double d : v) finite = finite && std::isfinite(d);
    if (!finite) {
      ++log.nan_rows;
      continue;
    }
    if (v[0] < last_t)
      throw Error(path + ": line " + std::to_string(line_no) + ": the time goes backwards (t = " +
                  std::to_string(v[0]) + " s after " + std::to_string(last_t) + " s)");
    last_t = v[0];
    rows.push_back(std::move(v));
  }
  const auto m = static_cast<Eigen::Index>(rows.size());
  log.t.resize(m);
  log.q.resize(m, n);
  log.x.resize(m, n + 1);
  log.f.resize(m, n + 1);
  if (nu > 0) log.u.resize(m, n + 1);
  for (Eigen::Index k = 0; k < m; ++k) {
    const auto& v = rows[static_cast<std::size_t>(k)];
    std::size_t c = 0;
    log.t(k) = v[c++];
    for (int j = 0; j < n; ++j) log.q(k, j) = v[c++];
    for (int i = 0; i < n + 1; ++i) log.x(k, i) = v[c++];
    for (int i = 0; i < n + 1; ++i) log.f(k, i) = v[c++];
    if (nu > 0)
      for (int i = 0; i < n + 1; ++i) log.u(k, i) = v[c++];
  }
  return log;
}

double ArmFit::value(double q) const {
  double v = 0;
  for (std::size_t p = coefficients.size(); p-- > 0;) v = v * q + coefficients[p];
  return v;
}

double ArmFit::std_error(double q) const {
  if (coefficients.empty()) return 0.0;
  Eigen::VectorXd powers(static_cast<Eigen::Index>(coefficients.size()));
  double x = 1.0;
  for (Eigen::Index p = 0; p < powers.size(); ++p, x *= q) powers(p) = x;
  return std::sqrt(std::max(0.0, powers.dot(covariance * powers)));
}

Eigen::MatrixXd IdentifyResult::R_at(const Eigen::VectorXd& q) const {
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(n, n + 1);
  for (int i = 0; i < n + 1; ++i)
    for (int j = 0; j < n; ++j) {
      R(j, i) = tendons[static_cast<std::size_t>(i)].arms[static_cast<std::size_t>(j)].value(q(j));
    }
  return R;
}

IdentifyResult identify(const IdentifyLog& log, const IdentifySettings& st) {
  const int n = static_cast<int>(log.q.cols());
  const std::string& src = log.source;
  if (st.max_order < 0 || st.max_order > kMaxArmOrder)
    throw Error("--order " + std::to_string(st.max_order) + ": between 0 and " + std::to_string(kMaxArmOrder));
  if (st.prior && st.prior->n() != n)
    throw Error(src + ": the log has " + std::to_string(n) + " joints, the prior finger " + st.prior->source + " " +
                std::to_string(st.prior->n()));
  const Eigen::Index m = log.q.rows();
  if (m < 20) throw Error(src + ": " + std::to_string(m) + " usable samples; a fit needs hundreds");
  IdentifyResult res;
  res.n = n;
  res.samples = static_cast<int>(m);
  res.nan_rows = log.nan_rows;
  res.q_min = log.q.colwise().minCoeff().transpose();
  res.q_max = log.q.colwise().maxCoeff().transpose();
  for (int j = 0; j < n; ++j) {
    const double travel = (res.q_max(j) - res.q_min(j)) / kDegree;
    if (travel < st.min_joint_travel_deg) {
      const std::string name =
          st.prior ? st.prior->joints[static_cast<std::size_t>(j)] : log.joints[static_cast<std::size_t>(j)];
      std::ostringstream os;
      os.precision(3);
      os << src << ": joint " << j << " (" << name << ") never moves: it stays within " << res.q_min(j) / kDegree
         << " .. " << res.q_max(j) / kDegree << " deg, under " << st.min_joint_travel_deg
         << " deg of travel (its moment arms cannot be told from the offset; sweep it over its range)";
      throw Error(os.str());
    }
  }
  // The slack threshold: from the noise of the lowest readings unless given.
  double slack = st.slack_below;
  if (slack < 0) {
    slack = 0.5;
    for (int i = 0; i < n + 1; ++i) {
      std::vector<double> low;
      for (Eigen::Index k = 0; k < m; ++k)
        if (std::abs(log.f(k, i)) < 2.0) low.push_back(log.f(k, i));
      if (low.size() < 20) continue;
      double mean = 0, sq = 0;
      for (double v : low) mean += v;
      mean /= static_cast<double>(low.size());
      for (double v : low) sq += (v - mean) * (v - mean);
      slack = std::max(slack, std::min(2.0, 5.0 * std::sqrt(sq / static_cast<double>(low.size()))));
    }
  }
  res.slack_below = slack;
  // Each tendon's taut samples; a tendon near slack (the two samples
  // either side of a slack one) is left out too, as its stretch is not its
  // tension / k. Every tendon is checked before any is fitted.
  std::vector<std::vector<int>> taut_rows(static_cast<std::size_t>(n + 1));
  for (int i = 0; i < n + 1; ++i) {
    std::vector<bool> taut(static_cast<std::size_t>(m));
    for (Eigen::Index k = 0; k < m; ++k) taut[static_cast<std::size_t>(k)] = log.f(k, i) >= slack;
    std::vector<int>& rows = taut_rows[static_cast<std::size_t>(i)];
    for (Eigen::Index k = 0; k < m; ++k) {
      bool use = true;
      for (Eigen::Index d = -2; d <= 2 && use; ++d) {
        const Eigen::Index kk = std::clamp<Eigen::Index>(k + d, 0, m - 1);
        use = taut[static_cast<std::size_t>(kk)];
      }
      if (use) rows.push_back(static_cast<int>(k));
    }
    if (rows.empty())
      throw Error(src + ": tendon " + std::to_string(i) + " is slack throughout (f" + std::to_string(i) + " below " +
                  std::to_string(slack) + " N in every sample): nothing to fit");
  }
  for (int i = 0; i < n + 1; ++i) {
    TendonFit fit;
    const std::vector<int>& rows = taut_rows[static_cast<std::size_t>(i)];
    fit.slack_samples = static_cast<int>(m) - static_cast<int>(rows.size());
    Terms terms;
    terms.n = n;
    terms.active.assign(static_cast<std::size_t>(n), true);
    if (st.prior)
      for (int j = 0; j < n; ++j) {
        bool zero = st.prior->R(j, i) == 0.0;
        for (const auto& t : st.prior->R_terms) zero = zero && t(j, i) == 0.0;
        terms.active[static_cast<std::size_t>(j)] = !zero;
      }
    // The order by held-out error: the lowest within 2% of the best.
    for (int p = 0; p <= st.max_order; ++p) {
      terms.order = p;
      if (static_cast<int>(rows.size()) < 10 * terms.columns()) {
        if (p == 0)
          throw Error(src + ": tendon " + std::to_string(i) + " is taut in " + std::to_string(rows.size()) +
                      " samples, too few for " + std::to_string(terms.columns()) + " parameters (10 per parameter)");
        break;
      }
      fit.held_out_rms.push_back(held_out(log, i, rows, terms));
    }
    const double best = *std::min_element(fit.held_out_rms.begin(), fit.held_out_rms.end());
    int order = 0;
    while (fit.held_out_rms[static_cast<std::size_t>(order)] > 1.02 * best) ++order;
    terms.order = order;
    // Fit; an arm whose every coefficient lies within 3 standard errors of
    // zero is not told from zero: dropped, and the rest refitted.
    Lsq lsq;
    for (int pass = 0; pass <= n; ++pass) {
      lsq = solve(design(log, i, rows, terms), column(log.x, i, rows));
      if (!lsq.ok)
        throw Error(src + ": tendon " + std::to_string(i) +
                    ": the regression is singular (the joints move together, or a tension never changes): excite "
                    "each joint and the internal tension on their own");
      int drop = -1;
      double weakest = 3.0;
      Eigen::Index c = 2;
      for (int j = 0; j < n; ++j) {
        if (!terms.active[static_cast<std::size_t>(j)]) continue;
        double strongest = 0;
        for (int p = 0; p <= order; ++p, ++c) strongest = std::max(strongest, std::abs(lsq.beta(c)) / lsq.se(c));
        if (strongest < weakest) {
          weakest = strongest;
          drop = j;
        }
      }
      if (drop < 0) break;
      terms.active[static_cast<std::size_t>(drop)] = false;
    }
    fit.order = order;
    fit.samples = static_cast<int>(rows.size());
    fit.residual_rms = lsq.rms;
    fit.condition = lsq.condition;
    {
      const Eigen::VectorXd r = column(log.x, i, rows) - design(log, i, rows, terms) * lsq.beta;
      fit.residual = Eigen::VectorXd::Constant(m, std::numeric_limits<double>::quiet_NaN());
      for (std::size_t k = 0; k < rows.size(); ++k) fit.residual(rows[k]) = r(static_cast<Eigen::Index>(k));
    }
    fit.offset = lsq.beta(0);
    fit.offset_se = lsq.se(0);
    if (!(lsq.beta(1) > 0))
      throw Error(src + ": tendon " + std::to_string(i) +
                  ": the fitted compliance is not positive (the tension never varies independently of the pose: "
                  "vary the internal tension, tendon-sim excite)");
    fit.stiffness = 1.0 / lsq.beta(1);
    fit.stiffness_se = lsq.se(1) / (lsq.beta(1) * lsq.beta(1));
    Eigen::Index c = 2;
    for (int j = 0; j < n; ++j) {
      ArmFit a;
      a.zero_in_prior = st.prior && st.prior->R(j, i) == 0.0 && [&] {
        for (const auto& t : st.prior->R_terms)
          if (t(j, i) != 0.0) return false;
        return true;
      }();
      if (terms.active[static_cast<std::size_t>(j)]) {
        a.covariance = lsq.covariance.block(c, c, order + 1, order + 1);
        for (int p = 0; p <= order; ++p, ++c) {
          a.coefficients.push_back(lsq.beta(c));
          a.standard_error.push_back(lsq.se(c));
        }
      }
      fit.arms.push_back(std::move(a));
    }
    // The actuator: u_i = r_i f_i + xdot_i / G_i(0) + m_i xddot_i on the
    // taut samples, the rates by central differences.
    if (log.u.size() > 0) {
      std::vector<int> inner;
      for (int k : rows)
        if (k > 0 && k + 1 < m && log.t(k + 1) > log.t(k - 1)) inner.push_back(k);
      if (inner.size() > 30) {
        Eigen::MatrixXd A(static_cast<Eigen::Index>(inner.size()), 3);
        Eigen::VectorXd y(A.rows());
        for (std::size_t kk = 0; kk < inner.size(); ++kk) {
          const int k = inner[kk];
          const double h1 = log.t(k) - log.t(k - 1), h2 = log.t(k + 1) - log.t(k);
          const double v1 = (log.x(k, i) - log.x(k - 1, i)) / std::max(h1, 1e-12);
          const double v2 = (log.x(k + 1, i) - log.x(k, i)) / std::max(h2, 1e-12);
          const auto r = static_cast<Eigen::Index>(kk);
          A(r, 0) = log.f(k, i);
          A(r, 1) = (log.x(k + 1, i) - log.x(k - 1, i)) / (h1 + h2);
          A(r, 2) = (v2 - v1) / (0.5 * (h1 + h2));
          y(r) = log.u(k, i);
        }
        const Lsq u = solve(A, y);
        if (u.ok && u.beta(1) > 0) {
          fit.actuator_fitted = true;
          fit.stall_voltage = u.beta(0);
          fit.stall_voltage_se = u.se(0);
          fit.dc_gain = 1.0 / u.beta(1);
          fit.dc_gain_se = u.se(1) / (u.beta(1) * u.beta(1));
        }
      }
    }
    res.tendons.push_back(std::move(fit));
  }
  return res;
}

}  // namespace tendon::experiments
