#include "tools/identify/identify.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <sstream>

#include <Eigen/Dense>

#include "config/parse.hpp"
#include "controller/tick_signals.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "kinematics/kinematics.hpp"

namespace robotenis::tools {
namespace {

constexpr std::size_t kMaxLogBytes = std::size_t{1} << 30;  // a day at 1 kHz is about 2 GB: take a part
constexpr int kMinHalfWindow = 2, kMaxHalfWindow = 500;
constexpr int kMinDegree = 2, kMaxDegree = 7;
constexpr double kMaxState = 255.0;      // ControllerState is a byte
constexpr double kSpacing = 1e-3;        // relative, of the rows' spacing
constexpr double kRankTolerance = 1e-9;  // smallest / largest singular value of the scaled regressor
constexpr int kBaseParams = 4;
constexpr double kSaturatedShare = 0.98;  // a torque this close to the drive's limit may be clamped
constexpr int kAllParams = 6;
constexpr int kIntegralOffsets = kAllParams;   // the drives' integrals at the log's start, one per arm
constexpr int kIntegralGain = kAllParams + 3;  // the drives' K_I (IdentifyOptions::drive_integral)
constexpr int kMaxParams = kIntegralGain + 1;

/// One cell as a number, or an error naming the line and the column.
Result<double> cell(const std::string& text, const std::string& name, std::size_t line, const std::string& column) {
  const char* s = text.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s, &end);
  if (end == s || *end != '\0' || errno == ERANGE || !std::isfinite(v)) {
    return make_error(Status::kInvalidArgument, "log '%s' line %zu, column %s: '%s' is not a finite number",
                      name.c_str(), line, column.c_str(), text.c_str());
  }
  return v;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string item;
  std::istringstream in(line);
  while (std::getline(in, item, ',')) {
    while (!item.empty() && (item.back() == '\r' || item.back() == ' ')) item.pop_back();
    while (!item.empty() && item.front() == ' ') item.erase(item.begin());
    out.push_back(item);
  }
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

// Fixed capacities: the firmware's EIGEN_NO_MALLOC reaches this host code too, so Eigen never
// allocates here (the equations live in std::vector).
using PolyVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDegree + 1, 1>;
using PolyMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDegree + 1, kMaxDegree + 1>;
using ParamVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxParams, 1>;
using ParamMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxParams, kMaxParams>;

/// Savitzky-Golay weights of a polynomial of degree `degree` fitted over rows -h..h: its value,
/// first and second derivative at row `at` (0: the centre; 0.5: half a row after it).
struct SavitzkyGolay {
  std::vector<double> w0, w1, w2;
  SavitzkyGolay(int h, int degree, double dt, double at) {
    const int d = degree + 1;
    auto powers = [d](double x) {
      PolyVec v(d);
      for (int k = 0; k < d; ++k) v[k] = std::pow(x, k);
      return v;
    };
    PolyMat g = PolyMat::Zero(d, d);
    for (int j = -h; j <= h; ++j) g += powers(j) * powers(j).transpose();
    const PolyMat gi = g.inverse();
    PolyVec value = powers(at), slope = PolyVec::Zero(d), curve = PolyVec::Zero(d);
    for (int k = 1; k < d; ++k) slope[k] = k * std::pow(at, k - 1);
    for (int k = 2; k < d; ++k) curve[k] = k * (k - 1) * std::pow(at, k - 2);
    for (int j = -h; j <= h; ++j) {
      const PolyVec c = gi * powers(j);
      w0.push_back(value.dot(c));
      w1.push_back(slope.dot(c) / dt);
      w2.push_back(curve.dot(c) / (dt * dt));
    }
  }
};

template <typename Row>
Vec3 apply(const std::vector<double>& w, const std::vector<Row>& rows, std::size_t centre, int h) {
  Vec3 s = Vec3::Zero();
  for (int j = -h; j <= h; ++j) {
    const Row& r = rows[centre + static_cast<std::size_t>(j)];
    const double c = w[static_cast<std::size_t>(j) + static_cast<std::size_t>(h)];
    for (Eigen::Index k = 0; k < 3; ++k) s[k] += c * r[static_cast<std::size_t>(k)];
  }
  return s;
}

const char* const kParamNames[kMaxParams] = {
    "inertia.arm_motor_inertia_kgm2", "inertia.arm_mass_kg",
    "inertia.forearm_mass_kg",        "inertia.platform_mass_kg",
    "friction_viscous_Nms_per_rad",   "friction_coulomb_Nm",
    "drive_integral_offset1_Nm",      "drive_integral_offset2_Nm",
    "drive_integral_offset3_Nm",      "drive.velocity_integral_gain_Nm_per_rad"};

double& param_of(RobotParams& p, int k) {
  switch (k) {
    case 0: return p.inertia.arm_motor_inertia_kgm2;
    case 1: return p.inertia.arm_mass_kg;
    case 2: return p.inertia.forearm_mass_kg;
    default: return p.inertia.platform_mass_kg;
  }
}

}  // namespace

Result<IdentifyLog> parse_identify_log(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::string line;
  std::size_t line_no = 0;
  // The header: the first line that is not a comment.
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    header = split(line);
    break;
  }
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  auto need = [&](const std::string& c) -> Result<std::size_t> {
    const auto it = col.find(c);
    if (it == col.end()) {
      return make_error(Status::kInvalidArgument, "log '%s': no column '%s' (robotenis sim --log writes it)",
                        name.c_str(), c.c_str());
    }
    return it->second;
  };
  ROBOTENIS_ASSIGN_OR_RETURN(const std::size_t c_t, need("t"));
  ROBOTENIS_ASSIGN_OR_RETURN(const std::size_t c_state, need("state"));
  std::array<std::size_t, 3> c_alpha{}, c_tau{}, c_ref{};
  bool has_tau = true, has_ref = true;
  for (std::size_t i = 0; i < 3; ++i) {
    const std::string n = std::to_string(i + 1);
    ROBOTENIS_ASSIGN_OR_RETURN(c_alpha[i], need("alpha" + n));
    has_tau = has_tau && col.count("torque" + n) != 0;
    has_ref = has_ref && col.count("vel_ref" + n) != 0;
    if (has_tau) c_tau[i] = col["torque" + n];
    if (has_ref) c_ref[i] = col["vel_ref" + n];
  }
  IdentifyLog log;
  double t_last = 0.0;
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> cells = split(line);
    if (cells.size() != header.size()) {
      return make_error(Status::kInvalidArgument, "log '%s' line %zu: %zu cells, the header has %zu", name.c_str(),
                        line_no, cells.size(), header.size());
    }
    ROBOTENIS_ASSIGN_OR_RETURN(const double t, cell(cells[c_t], name, line_no, "t"));
    ROBOTENIS_ASSIGN_OR_RETURN(const double state, cell(cells[c_state], name, line_no, "state"));
    if (state < 0.0 || state > kMaxState || state != std::floor(state)) {
      return make_error(Status::kInvalidArgument, "log '%s' line %zu, column state: %g is not a controller state",
                        name.c_str(), line_no, state);
    }
    std::array<double, 3> a{}, tau{}, ref{};
    for (std::size_t i = 0; i < 3; ++i) {
      const std::string n = std::to_string(i + 1);
      ROBOTENIS_ASSIGN_OR_RETURN(a[i], cell(cells[c_alpha[i]], name, line_no, "alpha" + n));
      if (has_tau) {
        ROBOTENIS_ASSIGN_OR_RETURN(tau[i], cell(cells[c_tau[i]], name, line_no, "torque" + n));
      }
      if (has_ref) {
        ROBOTENIS_ASSIGN_OR_RETURN(ref[i], cell(cells[c_ref[i]], name, line_no, "vel_ref" + n));
      }
    }
    if (rows == 1) log.period_s = t - t_last;
    // The spacing to a thousandth of a period: the log's numbers are printed to a few digits.
    if (rows >= 1 && (!(log.period_s > 0.0) || std::fabs(t - t_last - log.period_s) > kSpacing * log.period_s)) {
      return make_error(Status::kInvalidArgument, "log '%s' line %zu: t = %.9g, the rows are not evenly spaced",
                        name.c_str(), line_no, t);
    }
    t_last = t;
    log.state.push_back(static_cast<int>(state));
    log.alpha_rad.push_back(a);
    if (has_tau) log.tau_Nm.push_back(tau);
    if (has_ref) log.vel_ref.push_back(ref);
    ++rows;
  }
  if (rows < 2) return make_error(Status::kInvalidArgument, "log '%s': fewer than two rows", name.c_str());
  return log;
}

Result<IdentifyLog> read_identify_log(const std::string& path) {
  ROBOTENIS_ASSIGN_OR_RETURN(const std::string text, config::read_regular_file(path, "log", kMaxLogBytes));
  return parse_identify_log(text, path);
}

namespace {

Result<void> check_options(const IdentifyLog& log, const IdentifyOptions& o) {
  if (o.half_window < kMinHalfWindow || o.half_window > kMaxHalfWindow) {
    return make_error(Status::kInvalidArgument, "the filter's half window must be %d..%d rows, got %d", kMinHalfWindow,
                      kMaxHalfWindow, o.half_window);
  }
  if (o.degree < kMinDegree || o.degree > kMaxDegree || 2 * o.half_window < o.degree + 1) {
    return make_error(Status::kInvalidArgument,
                      "the filter's degree must be %d..%d and below the window's %d rows, got %d", kMinDegree,
                      kMaxDegree, 2 * o.half_window + 1, o.degree);
  }
  if (o.command_delay_rows < 0 || o.command_delay_rows > kMaxHalfWindow) {
    return make_error(Status::kInvalidArgument, "the command delay must be 0..%d rows, got %d", kMaxHalfWindow,
                      o.command_delay_rows);
  }
  if (!std::isfinite(o.coulomb_smoothing_rad_s) || o.coulomb_smoothing_rad_s <= 0.0) {
    return make_error(Status::kInvalidArgument, "the Coulomb smoothing must be > 0 rad/s");
  }
  if (!(log.period_s > 0.0)) return make_error(Status::kInvalidArgument, "the log's rows are not spaced in time");
  const std::size_t n = log.alpha_rad.size();
  const bool drive = o.torque == TorqueSource::kDrive;
  if (drive && o.drive_integral) {
    return make_error(Status::kInvalidArgument,
                      "the drives' K_I is fitted from the velocity references, not the drives' torque");
  }
  if ((drive ? log.tau_Nm.size() : log.vel_ref.size()) != n || log.state.size() != n) {
    return make_error(Status::kInvalidArgument, "the log has no %s columns",
                      drive ? "torque1..3 (the drives' torque)" : "vel_ref1..3 (the velocity references)");
  }
  return {};
}

/// The stacked equations: p regressor values a row, the torque, the arm.
struct Equations {
  int p = 0;
  std::vector<int> name;  // each column's index in kParamNames
  std::vector<double> y, torque;
  std::vector<int> arm;
  std::size_t samples = 0;
};

/// The torque each row stands for: the drives' samples, or each tick's mean from its reference.
/// `integral_rows` (if given) gets each tick's mean drive integral, T x the references applied less the
/// shaft's turn, up to the constant where the log starts; with o.drive_integral the torques leave
/// out K_I times it, which the fit takes as a parameter of its own.
std::vector<std::array<double, 3>> torques(const RobotParams& base, const IdentifyLog& log, const IdentifyOptions& o,
                                           std::vector<std::array<double, 3>>* integral_rows = nullptr) {
  if (o.torque == TorqueSource::kDrive) return log.tau_Nm;
  const std::size_t n = log.alpha_rad.size();
  std::vector<std::array<double, 3>> mean_tau(n);
  if (integral_rows != nullptr) integral_rows->assign(n, {});
  const auto delay = static_cast<std::size_t>(o.command_delay_rows);
  // A PI drive adds K_I times its integral of (reference - rate): T x the references applied less
  // the shaft's turn, up to a constant (where the log starts), which the fit takes per arm.
  const double ki = o.drive_integral ? 0.0 : base.drive.velocity_integral_gain_Nm_per_rad;
  const double t = log.period_s;
  std::array<double, 3> applied{};
  for (std::size_t i = delay; i + 1 < n; ++i) {
    for (std::size_t k = 0; k < 3; ++k) {
      const double ref = log.vel_ref[i - delay][k];
      const double step = (log.alpha_rad[i + 1][k] - log.alpha_rad[i][k]) / t;
      const double turned = log.alpha_rad[i][k] - log.alpha_rad[0][k];
      const double integral = applied[k] - turned + 0.5 * t * (ref - step);  // the tick's mean
      mean_tau[i][k] = base.drive.velocity_gain_Nms_per_rad * (ref - step) + ki * integral;
      if (integral_rows != nullptr) (*integral_rows)[i][k] = integral;
      applied[k] += t * ref;
    }
  }
  return mean_tau;
}

/// For each row, how many rows before it are usable: running the motion, every drive below its
/// torque limit (a saturated drive does not give the torque eq. 10 says), a known pose.
std::vector<int> usable_prefix(const RobotParams& base, const IdentifyLog& log,
                               const std::vector<std::array<double, 3>>& arm_rad,
                               const std::vector<std::array<double, 3>>& tau,
                               std::vector<std::array<double, 3>>& platform, const DeltaKinematics& kin) {
  const std::size_t n = log.alpha_rad.size();
  const double saturated_Nm = kSaturatedShare * base.drive.torque_limit_Nm;
  std::vector<int> usable(n + 1, 0);
  platform.assign(n, {});
  for (std::size_t i = 0; i < n; ++i) {
    bool ok = log.state[i] == static_cast<int>(ControllerState::kRunning);
    for (const double t : tau[i]) ok = ok && std::fabs(t) < saturated_Nm;
    const auto& a = arm_rad[i];
    const Result<Vec3> x = kin.forward(Vec3(a[0], a[1], a[2]));
    if (x.ok()) platform[i] = {x->x(), x->y(), x->z()};
    usable[i + 1] = usable[i] + (ok && x.ok() ? 1 : 0);
  }
  return usable;
}

Result<Equations> equations(const RobotParams& base, const IdentifyLog& log, const IdentifyOptions& o) {
  const std::size_t n = log.alpha_rad.size();
  const bool drive = o.torque == TorqueSource::kDrive;
  const int h = o.half_window;
  const auto hs = static_cast<std::size_t>(h);
  Equations eq;
  // A PI drive's integral at the log's start, per arm: unknown constants the fit takes too; and
  // with o.drive_integral its K_I.
  const bool fit_ki = !drive && o.drive_integral;
  const bool pi = !drive && (base.drive.velocity_integral_gain_Nm_per_rad > 0.0 || fit_ki);
  for (int k = 0; k < kBaseParams; ++k) eq.name.push_back(k);
  if (o.friction) eq.name.insert(eq.name.end(), {kBaseParams, kBaseParams + 1});
  if (pi) eq.name.insert(eq.name.end(), {kIntegralOffsets, kIntegralOffsets + 1, kIntegralOffsets + 2});
  if (fit_ki) eq.name.push_back(kIntegralGain);
  eq.p = static_cast<int>(eq.name.size());
  // The drives' torque is a sample at the row's instant; the velocity references give the mean
  // torque over the tick after it (eq. 10: K_V (ref - the mean rate, which is the angle's step)),
  // which pairs with the motion half a tick later.
  const SavitzkyGolay sg(h, o.degree, log.period_s, drive ? 0.0 : 0.5);
  const SavitzkyGolay centred(h, o.degree, log.period_s, 0.0);
  std::vector<std::array<double, 3>> integral_rows;
  const std::vector<std::array<double, 3>> tau_rows = torques(base, log, o, fit_ki ? &integral_rows : nullptr);
  const DeltaKinematics kin(base);
  // The arms' angles: through an elastic gear the motor's encoder reads them plus the wind-up τ/k
  // (τ at the row's instant: the mean of the ticks either side).
  std::vector<std::array<double, 3>> arm_rad = log.alpha_rad;
  const double k_gear = base.drive.gear_stiffness_Nm_per_rad;
  if (k_gear > 0.0) {
    for (std::size_t i = 1; i + 1 < n; ++i) {
      for (std::size_t k = 0; k < 3; ++k) arm_rad[i][k] -= 0.5 * (tau_rows[i - 1][k] + tau_rows[i][k]) / k_gear;
    }
  }
  std::vector<std::array<double, 3>> platform;
  const std::vector<int> usable = usable_prefix(base, log, arm_rad, tau_rows, platform, kin);
  if (pi) {
    // A PI drive at its torque limit holds its integral (anti-windup), which the log does not show:
    // every torque after it would be off by what it held.
    const double saturated_Nm = kSaturatedShare * base.drive.torque_limit_Nm;
    for (std::size_t i = 0; i < n; ++i) {
      if (log.state[i] != static_cast<int>(ControllerState::kRunning)) continue;
      for (const double t : tau_rows[i]) {
        if (std::fabs(t) >= saturated_Nm) {
          return make_error(Status::kInvalidArgument,
                            "row %zu: a PI drive at its torque limit (its integral is then unknown): fly slower",
                            i + 1);
        }
      }
    }
  }
  // The regressor's columns: the inverse dynamics with one parameter doubled, less the base's.
  const InverseDynamics dyn0(base, DynamicsModel::kFull);
  std::vector<InverseDynamics> dyn;
  std::array<double, kBaseParams> delta{};
  for (int k = 0; k < kBaseParams; ++k) {
    RobotParams twice = base;
    delta[static_cast<std::size_t>(k)] = param_of(twice, k);
    param_of(twice, k) *= 2.0;
    dyn.emplace_back(twice, DynamicsModel::kFull);
  }
  const auto delay = static_cast<std::size_t>(o.command_delay_rows);
  for (std::size_t c = hs + delay; c + hs + 1 < n; ++c) {
    if (usable[c + hs + 2] - usable[c - hs] != 2 * h + 2) continue;
    const Vec3 pos = apply(sg.w0, platform, c, h);
    const Vec3 vel = apply(sg.w1, platform, c, h);
    const Vec3 acc = apply(sg.w2, platform, c, h);
    const Result<JointMotion> jm = kin.inverse_motion(pos, vel, acc);
    const Result<DynamicsResult> r0 = dyn0.compute(kin, pos, vel, acc);
    if (!jm.ok() || !r0.ok()) continue;
    const Vec3 tau = apply(centred.w0, tau_rows, c, h);
    const Vec3 integral = fit_ki ? apply(centred.w0, integral_rows, c, h) : Vec3::Zero();
    std::array<Vec3, kBaseParams> y{};
    bool ok = true;
    for (std::size_t k = 0; k < y.size() && ok; ++k) {
      const Result<DynamicsResult> rk = dyn[k].compute(kin, pos, vel, acc);
      ok = rk.ok();
      if (ok) y[k] = (rk->tau_Nm - r0->tau_Nm) / delta[k];
    }
    if (!ok) continue;
    // What the parameters do not explain (zero for a model linear in them; kept exact anyway).
    Vec3 offset = r0->tau_Nm;
    for (std::size_t k = 0; k < y.size(); ++k) offset -= y[k] * delta[k];
    for (Eigen::Index i = 0; i < 3; ++i) {
      const double rate = jm->alpha_dot_rad_s[i];
      for (std::size_t k = 0; k < y.size(); ++k) eq.y.push_back(y[k][i]);
      if (o.friction) {
        eq.y.push_back(rate);
        eq.y.push_back(std::tanh(rate / o.coulomb_smoothing_rad_s));
      }
      if (pi) {
        for (Eigen::Index j = 0; j < 3; ++j) eq.y.push_back(j == i ? 1.0 : 0.0);
      }
      if (fit_ki) eq.y.push_back(-integral[i]);  // the torque left out: K_I x the integral
      eq.torque.push_back(tau[i] - offset[i]);
      eq.arm.push_back(static_cast<int>(i));
    }
    ++eq.samples;
  }
  return eq;
}

Result<Identification> identify_once(const RobotParams& base, const IdentifyLog& log, const IdentifyOptions& o) {
  ROBOTENIS_ASSIGN_OR_RETURN(const Equations eq, equations(base, log, o));
  const int p = eq.p;
  const std::vector<double>& rows = eq.y;
  const std::vector<double>& torque = eq.torque;
  const std::vector<int>& arm = eq.arm;
  const std::size_t samples = eq.samples;
  const auto m = static_cast<Eigen::Index>(torque.size());
  if (m < Eigen::Index{4} * p) {
    return make_error(Status::kInvalidArgument,
                      "%zu usable rows: too few (a window of %d rows must be running the motion, with a known pose)",
                      samples, 2 * o.half_window + 1);
  }
  auto row = [&rows, p](Eigen::Index e) {
    ParamVec r(p);
    for (int k = 0; k < p; ++k) r[k] = rows[static_cast<std::size_t>(e * p + k)];
    return r;
  };
  auto arm_of = [&arm](Eigen::Index e) { return static_cast<std::size_t>(arm[static_cast<std::size_t>(e)]); };
  // Column scaling: the normal equations of the regressor with unit columns.
  ParamVec scale = ParamVec::Zero(p);
  for (Eigen::Index e = 0; e < m; ++e) scale += row(e).cwiseAbs2();
  scale = scale.cwiseSqrt().cwiseMax(1e-300);
  std::array<double, 3> weight{1.0, 1.0, 1.0};
  ParamMat normal;
  ParamVec theta = ParamVec::Zero(p);
  for (int pass = 0; pass < 2; ++pass) {
    normal = ParamMat::Zero(p, p);
    ParamVec rhs = ParamVec::Zero(p);
    for (Eigen::Index e = 0; e < m; ++e) {
      const ParamVec r = row(e).cwiseQuotient(scale);
      const double w = weight[arm_of(e)];
      normal += w * r * r.transpose();
      rhs += w * torque[static_cast<std::size_t>(e)] * r;
    }
    const ParamVec theta_scaled = normal.ldlt().solve(rhs);
    theta = theta_scaled.cwiseQuotient(scale);
    if (pass == 0) {  // each arm's residual variance weights the second pass
      std::array<double, 3> ss{}, cnt{};
      for (Eigen::Index e = 0; e < m; ++e) {
        const double r = torque[static_cast<std::size_t>(e)] - row(e).dot(theta);
        ss[arm_of(e)] += r * r;
        cnt[arm_of(e)] += 1.0;
      }
      for (std::size_t i = 0; i < 3; ++i) {
        const double var = ss[i] / std::max(1.0, cnt[i]);
        weight[i] = var > 0.0 ? 1.0 / var : 1.0;
      }
      const double wmax = *std::max_element(weight.begin(), weight.end());
      for (double& w : weight) w /= wmax;  // only the ratios matter
    }
  }
  // The condition number of the weighted, column-scaled regressor: the square root of its normal matrix's.
  const Eigen::SelfAdjointEigenSolver<ParamMat> eig(normal);
  const ParamVec ev = eig.eigenvalues().cwiseMax(0.0);
  Identification out;
  const double emax = ev.maxCoeff(), emin = ev.minCoeff();
  out.condition_number = emin > 0.0 ? std::sqrt(emax / emin) : std::numeric_limits<double>::infinity();
  if (!(emin > kRankTolerance * kRankTolerance * emax)) {
    Eigen::Index worst = 0;
    Eigen::Index smallest = 0;
    (void)ev.minCoeff(&smallest);
    eig.eigenvectors().col(smallest).cwiseAbs().maxCoeff(&worst);
    return make_error(Status::kInvalidArgument,
                      // Short enough for an error's context (128 bytes) with the longest name.
                      "the motion does not excite %s (condition %.3g): fly one from identify --excite",
                      kParamNames[eq.name[static_cast<std::size_t>(worst)]], out.condition_number);
  }
  // The standard errors: sigma^2 (A^T W A)^-1 of the weighted fit, back in the parameters' units.
  double wss = 0.0;
  std::array<double, 3> ss{}, tt{}, cnt{};
  for (Eigen::Index e = 0; e < m; ++e) {
    const double b = torque[static_cast<std::size_t>(e)];
    const double r = b - row(e).dot(theta);
    wss += weight[arm_of(e)] * r * r;
    ss[arm_of(e)] += r * r;
    tt[arm_of(e)] += b * b;
    cnt[arm_of(e)] += 1.0;
  }
  const double sigma2 = wss / static_cast<double>(m - p);
  const ParamMat cov_scaled = sigma2 * normal.inverse();
  for (std::size_t i = 0; i < 3; ++i) {
    out.rms_residual_Nm[i] = std::sqrt(ss[i] / cnt[i]);
    out.rms_torque_Nm[i] = std::sqrt(tt[i] / cnt[i]);
  }
  out.samples = samples;
  out.robot = base;
  for (int k = 0; k < p; ++k) {
    const double v = theta[k];
    const double se = std::sqrt(std::max(0.0, cov_scaled(k, k))) / scale[k];
    out.params.push_back({kParamNames[eq.name[static_cast<std::size_t>(k)]], v, se});
    const int id = eq.name[static_cast<std::size_t>(k)];
    if (id < kBaseParams) param_of(out.robot, id) = v;
    if (id == kIntegralGain) out.robot.drive.velocity_integral_gain_Nm_per_rad = v;
  }
  const Result<void> valid = validate(out.robot);
  if (!valid.ok()) {
    return with_context(valid.error(), "the identified values are no robot (a poorly excited motion?)");
  }
  return out;
}

}  // namespace

namespace {
/// The stiffness search (IdentifyOptions::gear_stiffness), below: it calls identify() at each stiffness.
Result<Identification> identify_gear(const RobotParams& base, const IdentifyLog& log, const IdentifyOptions& o);
}  // namespace

// With the drives' K_I to find: a first fit takes it with the masses; the masses are then fitted
// again with it in the robot, so that the saturation check and an elastic gear's wind-up see the
// whole torque (the first fit's masses see only K_V's part there: 3.7 % off on the realistic plant).
Result<Identification> identify(const RobotParams& base, const IdentifyLog& log, const IdentifyOptions& o) {
  ROBOTENIS_TRY(check_options(log, o));
  if (o.gear_stiffness) return identify_gear(base, log, o);
  if (!o.drive_integral) return identify_once(base, log, o);
  ROBOTENIS_ASSIGN_OR_RETURN(const Identification first, identify_once(base, log, o));
  const IdentifiedParam ki = first.params.back();  // kIntegralGain: the last column
  RobotParams with_ki = base;
  with_ki.drive.velocity_integral_gain_Nm_per_rad = ki.value;
  IdentifyOptions again = o;
  again.drive_integral = false;
  Result<Identification> second = identify_once(with_ki, log, again);
  if (!second.ok()) return with_context(second.error(), "with the K_I found (%.4g N m/rad)", ki.value);
  second->params.push_back(ki);
  return second;
}

namespace {

/// The residual's sum of squares over every equation [N^2 m^2]: what the stiffness search minimises.
double residual_sum_of_squares(const Identification& id) {
  double s = 0.0;
  for (const double r : id.rms_residual_Nm) s += r * r * static_cast<double>(id.samples);
  return s;
}

/// identify() at one gear stiffness `k` (0: rigid, the rotor and the gear's damping then dropped).
Result<Identification> identify_at_stiffness(const RobotParams& base, double k, const IdentifyLog& log,
                                             const IdentifyOptions& o) {
  RobotParams r = base;
  r.drive.gear_stiffness_Nm_per_rad = k;
  if (k <= 0.0) {
    r.drive.rotor_inertia_kgm2 = 0.0;
    r.drive.gear_damping_Nms_per_rad = 0.0;
  }
  IdentifyOptions at = o;
  at.gear_stiffness = false;
  return identify(r, log, at);
}

// The stiffness search (IdentifyOptions::gear_stiffness). A fit that fails at a stiffness (the
// identified values no robot there, say) counts as the worst; if every one fails, the rigid fit's
// error is the answer.
Result<Identification> identify_gear(const RobotParams& base, const IdentifyLog& log, const IdentifyOptions& o) {
  constexpr double kFirstDecade = 3.0, kLastDecade = 7.0, kStep = 0.25;  // log10 k [N m/rad]
  constexpr double kTolerance = 0.002;                                   // decades: 0.5 % in k
  constexpr double kCurvatureStep = 0.02;                                // decades, for the standard error
  const double worst = std::numeric_limits<double>::infinity();
  const auto sse_at = [&](double decade) {
    const Result<Identification> id = identify_at_stiffness(base, std::pow(10.0, decade), log, o);
    return id.ok() ? residual_sum_of_squares(*id) : worst;
  };
  const Result<Identification> rigid = identify_at_stiffness(base, 0.0, log, o);
  double best_sse = rigid.ok() ? residual_sum_of_squares(*rigid) : worst;
  double best_decade = -1.0;  // rigid
  for (double d = kFirstDecade; d <= kLastDecade + 1e-9; d += kStep) {
    const double s = sse_at(d);
    if (s < best_sse) {
      best_sse = s;
      best_decade = d;
    }
  }
  if (best_decade < 0.0) {
    if (!rigid.ok()) return rigid;
    Identification out = *rigid;
    out.params.push_back({"drive.gear_stiffness_Nm_per_rad", 0.0, 0.0});
    return out;
  }
  // Golden section on [best - step, best + step].
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = best_decade - kStep, b = best_decade + kStep;
  double c = b - g * (b - a), d = a + g * (b - a);
  double fc = sse_at(c), fd = sse_at(d);
  while (b - a > kTolerance) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - g * (b - a);
      fc = sse_at(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + g * (b - a);
      fd = sse_at(d);
    }
  }
  const double decade = 0.5 * (a + b);
  const double k = std::pow(10.0, decade);
  ROBOTENIS_ASSIGN_OR_RETURN(Identification out, identify_at_stiffness(base, k, log, o));
  // The standard error from the residual's curvature in k: S(k) ~ S_min + (k - k^)^2 S''/2, and
  // var(k^) = 2 sigma^2 / S'' with sigma^2 = S_min / (equations - parameters).
  const double kl = std::pow(10.0, decade - kCurvatureStep), kh = std::pow(10.0, decade + kCurvatureStep);
  const double sl = sse_at(decade - kCurvatureStep), sh = sse_at(decade + kCurvatureStep);
  const double s0 = residual_sum_of_squares(out);
  const double curvature = 2.0 * ((sh - s0) / (kh - k) - (s0 - sl) / (k - kl)) / (kh - kl);
  const double equations = 3.0 * static_cast<double>(out.samples);
  const double sigma2 = s0 / std::max(1.0, equations - static_cast<double>(out.params.size() + 1));
  const double se = curvature > 0.0 ? std::sqrt(2.0 * sigma2 / curvature) : std::numeric_limits<double>::infinity();
  out.params.push_back({"drive.gear_stiffness_Nm_per_rad", k, se});
  return out;
}

}  // namespace

std::vector<Vec3> excitation_waypoints(const RobotParams& p, double margin) {
  Vec3 lo, hi;
  for (Eigen::Index k = 0; k < 3; ++k) {
    const double a = p.limits.workspace_min_m[static_cast<std::size_t>(k)];
    const double b = p.limits.workspace_max_m[static_cast<std::size_t>(k)];
    lo[k] = a + margin * (b - a);
    hi[k] = b - margin * (b - a);
  }
  const Vec3 c = 0.5 * (lo + hi);
  auto corner = [&](int i) {
    return Vec3((i & 1) != 0 ? hi.x() : lo.x(), (i & 2) != 0 ? hi.y() : lo.y(), (i & 4) != 0 ? hi.z() : lo.z());
  };
  std::vector<Vec3> w{c};
  // Through the centre to each corner and back: long strokes at the limits (inertia), in every
  // direction; then corner to corner around the top and the bottom faces and up and down the
  // edges (gravity and the platform's mass at every height).
  for (int i = 0; i < 8; ++i) {
    w.push_back(corner(i));
    w.push_back(c);
  }
  const int ring[4] = {0, 1, 3, 2};
  for (int level : {0, 4}) {
    for (int i : ring) w.push_back(corner(i + level));
  }
  for (int i : ring) {
    w.push_back(corner(i));
    w.push_back(corner(i + 4));
  }
  w.push_back(c);
  return w;
}

}  // namespace robotenis::tools
