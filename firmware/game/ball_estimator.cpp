#include "game/ball_estimator.hpp"

#include <cmath>

#include <Eigen/Cholesky>

namespace robotenis::game {

namespace {

using Mat23 = Eigen::Matrix<double, 2, 3>;
using Mat34 = Eigen::Matrix<double, 3, 4>;
constexpr int kFit = 6;  // the start's fit: position and velocity
using Mat6 = Eigen::Matrix<double, kFit, kFit>;
using Vec6 = Eigen::Matrix<double, kFit, 1>;
using Mat93 = Eigen::Matrix<double, kBallStates, 3>;
using Mat92 = Eigen::Matrix<double, kBallStates, 2>;
using Mat29 = Eigen::Matrix<double, 2, kBallStates>;

constexpr double kPi = 3.14159265358979323846;
constexpr double kMaxStep_s = 0.002;
// Central-difference increments: the triangulation's pixels [px]; the bounce
// step's position [m], velocity [m/s] and spin [rad/s]. Large enough that the
// bounce time's bisection (to 1e-9 s) is far below them, small against the
// flight's curvature.
constexpr double kPixelEps = 1e-3;
constexpr double kPosEps = 1e-4;
constexpr double kVelEps = 1e-4;
constexpr double kSpinEps = 1e-2;

bool positive(double v) { return std::isfinite(v) && v > 0.0; }
bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }
bool finite(const Pixel& p) { return std::isfinite(p.u) && std::isfinite(p.v); }

Error bad(const char* what, double value, double limit) {
  return Error{Status::kInvalidArgument, 0, what, value, limit};
}

Mat3 skew(const Vec3& a) {
  Mat3 m;
  m << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return m;
}

Vec9 to_vec(const BallState& s) {
  Vec9 x;
  x << s.p, s.v, s.w;
  return x;
}

BallState from_vec(const Vec9& x) {
  BallState s;
  s.p = x.segment<3>(0);
  s.v = x.segment<3>(3);
  s.w = x.segment<3>(kSpinAt);
  return s;
}

// The flight's transition over `h` linearised at `s` (the step's midpoint):
// x' = f(x) with f = (v, a(v, w), 0), Phi = I + A h + (A h)^2 / 2 + (A h)^3 / 6.
Mat9 flight_transition(const BallParams& b, const BallState& s, double h) {
  const double area = kPi * b.radius_m * b.radius_m;
  const double q = 0.5 * b.air_density_kg_m3 * area / b.mass_kg;
  const double kd = q * b.drag_coefficient;
  const double km = q * b.lift_coefficient * b.radius_m;
  const double speed = s.v.norm();
  Mat3 da_dv = km * skew(s.w);  // d(w x v)/dv = [w]x
  if (speed > 0.0) da_dv -= kd * (speed * Mat3::Identity() + s.v * s.v.transpose() / speed);
  const Mat3 da_dw = -km * skew(s.v);  // d(w x v)/dw = -[v]x
  Mat9 ah = Mat9::Zero();
  ah.block<3, 3>(0, 3) = h * Mat3::Identity();
  ah.block<3, 3>(3, 3) = h * da_dv;
  ah.block<3, 3>(kVelocityAt, kSpinAt) = h * da_dw;
  const Mat9 ah2 = ah * ah;
  return Mat9::Identity() + ah + 0.5 * ah2 + (1.0 / 6.0) * ah2 * ah;  // NOLINT(readability-magic-numbers): 3!
}

// White acceleration noise of density `qa` on each axis, a spin random walk of density `qw`.
void add_process_noise(Mat9& p, double h, double qa, double qw) {
  for (int i = 0; i < 3; ++i) {
    p(i, i) += qa * h * h * h / 3.0;
    p(i, i + 3) += qa * h * h / 2.0;
    p(i + 3, i) += qa * h * h / 2.0;
    p(i + 3, i + 3) += qa * h;
    p(i + kSpinAt, i + kSpinAt) += qw * h;
  }
}

void symmetrise(Mat9& p) { p = 0.5 * (p + p.transpose()).eval(); }

}  // namespace

const char* to_string(UpdateOutcome o) {
  switch (o) {
    case UpdateOutcome::kNone: return "none";
    case UpdateOutcome::kUpdated: return "updated";
    case UpdateOutcome::kUpdatedOneCamera: return "updated (one camera)";
    case UpdateOutcome::kRejected: return "rejected";
    case UpdateOutcome::kStale: return "stale";
    case UpdateOutcome::kDropout: return "dropout";
    case UpdateOutcome::kCollecting: return "collecting";
    case UpdateOutcome::kStarted: return "started";
    case UpdateOutcome::kIgnored: return "ignored";
    case UpdateOutcome::kLeft: return "left";
    case UpdateOutcome::kMalformed: return "malformed";
  }
  return "unknown";
}

Result<void> BallEstimatorConfig::validate() const {
  if (!positive(max_step_s) || max_step_s > kMaxStep_s) {
    return bad("max_step_s must be in (0, 0.002] s", max_step_s, kMaxStep_s);
  }
  if (!std::isfinite(accel_noise_psd) || accel_noise_psd < 0.0) {
    return bad("accel_noise_psd must be >= 0 [m^2/s^3]", accel_noise_psd, 0.0);
  }
  if (!std::isfinite(spin_noise_psd) || spin_noise_psd < 0.0) {
    return bad("spin_noise_psd must be >= 0 [rad^2/s^3]", spin_noise_psd, 0.0);
  }
  if (!std::isfinite(bounce_velocity_sigma_m_s) || bounce_velocity_sigma_m_s < 0.0) {
    return bad("bounce_velocity_sigma_m_s must be >= 0", bounce_velocity_sigma_m_s, 0.0);
  }
  if (!std::isfinite(bounce_spin_sigma_rad_s) || bounce_spin_sigma_rad_s < 0.0) {
    return bad("bounce_spin_sigma_rad_s must be >= 0", bounce_spin_sigma_rad_s, 0.0);
  }
  if (!positive(init_velocity_sigma_m_s)) {
    return bad("init_velocity_sigma_m_s must be > 0", init_velocity_sigma_m_s, 0.0);
  }
  for (int k = 0; k < 3; ++k) {
    if (!positive(init_spin_sigma_rad_s(k))) {
      return bad("init_spin_sigma_rad_s must be > 0 on each axis", init_spin_sigma_rad_s(k), 0.0);
    }
  }
  if (init_points != 2 && init_points != 3) {
    return bad("init_points must be 2 or 3", static_cast<double>(init_points), 3.0);
  }
  if (!positive(gate_chi2_3d)) return bad("gate_chi2_3d must be > 0", gate_chi2_3d, 0.0);
  if (!positive(gate_chi2_2d)) return bad("gate_chi2_2d must be > 0", gate_chi2_2d, 0.0);
  if (!positive(gap_s)) return bad("gap_s must be > 0 s", gap_s, 0.0);
  if (!std::isfinite(leave_below_z_m)) return bad("leave_below_z_m must be finite", leave_below_z_m, 0.0);
  if (!std::isfinite(leave_min_x_m)) return bad("leave_min_x_m must be finite", leave_min_x_m, 0.0);
  if (!std::isfinite(leave_vx_m_s)) return bad("leave_vx_m_s must be finite", leave_vx_m_s, 0.0);
  return {};
}

Result<void> BallEstimator::configure(const GameScene& scene, const BallEstimatorConfig& config) {
  configured_ = false;
  ROBOTENIS_TRY(config.validate());
  if (!positive(scene.camera_sigma_px)) {
    return bad("camera_sigma_px must be > 0 [px]", scene.camera_sigma_px, 0.0);
  }
  for (std::size_t i = 0; i < cameras_.size(); ++i) {
    const Result<Camera> c = Camera::make(scene.cameras[i]);
    if (!c.ok()) return with_context(c.error(), "ball estimator: camera %d", static_cast<int>(i) + 1);
    cameras_[i] = *c;
  }
  scene_ = scene;
  config_ = config;
  configured_ = true;
  counters_ = BallEstimatorCounters{};
  last_ = UpdateOutcome::kNone;
  tracking_ = false;
  n_points_ = 0;
  t_s_ = 0.0;
  return {};
}

void BallEstimator::drop_track() {
  if (tracking_) ++counters_.resets;
  tracking_ = false;
  n_points_ = 0;
}

void BallEstimator::reset() { drop_track(); }

Result<void> BallEstimator::start(double t_s, const BallState& s, const Mat9& cov) {
  if (!configured_) return make_error(Status::kNotReady, "ball estimator: not configured");
  if (!std::isfinite(t_s) || !finite(s.p) || !finite(s.v) || !finite(s.w) || !cov.allFinite()) {
    return bad("the start's time, state or covariance is not finite", 0.0, 0.0);
  }
  drop_track();
  state_ = s;
  cov_ = 0.5 * (cov + cov.transpose());
  t_s_ = t_s;
  last_accepted_s_ = t_s;
  tracking_ = true;
  ++counters_.tracks;
  return {};
}

bool BallEstimator::expire(double now_s) {
  if (!tracking_ || !(now_s - last_accepted_s_ > config_.gap_s)) return false;
  drop_track();
  return true;
}

Result<void> BallEstimator::triangulate_with_covariance(const Pixel& a, const Pixel& b, Vec3& p_T, Mat3& cov) const {
  if (!configured_) return make_error(Status::kNotReady, "ball estimator: not configured");
  const Result<Triangulated> t = triangulate(cameras_[0], a, cameras_[1], b);
  if (!t.ok()) return Error{Status::kMalformed, 0, "the two views do not triangulate (parallel rays)", 0.0, 0.0};
  p_T = t->p_T;
  // The Jacobian in (u_a, v_a, u_b, v_b) by central differences.
  Mat34 j;
  for (int k = 0; k < 4; ++k) {
    Pixel ap = a, am = a, bp = b, bm = b;
    double* plus = k == 0 ? &ap.u : k == 1 ? &ap.v : k == 2 ? &bp.u : &bp.v;
    double* minus = k == 0 ? &am.u : k == 1 ? &am.v : k == 2 ? &bm.u : &bm.v;
    *plus += kPixelEps;
    *minus -= kPixelEps;
    const Result<Triangulated> tp = triangulate(cameras_[0], ap, cameras_[1], bp);
    const Result<Triangulated> tm = triangulate(cameras_[0], am, cameras_[1], bm);
    if (!tp.ok() || !tm.ok()) {
      return Error{Status::kMalformed, 0, "the two views do not triangulate (parallel rays)", 0.0, 0.0};
    }
    j.col(k) = (tp->p_T - tm->p_T) / (2.0 * kPixelEps);
  }
  const double s2 = scene_.camera_sigma_px * scene_.camera_sigma_px;
  cov = s2 * j * j.transpose();
  return {};
}

BallState BallEstimator::step(const BallState& s, double h, bool& bounced) const {
  BallState x = s;
  bounced = false;
  // An estimate on or under the surface and still going down has bounced (the
  // measurement put it there): the contact first, which fly_over_table would
  // not detect from below.
  if (over_table(scene_.table, x.p) && x.p.z() <= scene_.ball.radius_m && x.v.z() < 0.0) {
    x = contact(scene_.ball, x, Vec3::UnitZ(), Vec3::Zero(), scene_.table.contact).out;
    bounced = true;
  }
  int bounces = 0;
  x = fly_over_table(scene_, x, h, h, &bounces);
  bounced = bounced || bounces > 0;
  return x;
}

void BallEstimator::propagate(BallState& s, Mat9* cov, double dt) const {
  if (!(dt > 0.0)) return;
  const double n = std::ceil(dt / config_.max_step_s - 1e-9);
  const int steps = n < 1.0 ? 1 : static_cast<int>(n);
  const double h = dt / static_cast<double>(steps);
  for (int i = 0; i < steps; ++i) {
    bool bounced = false;
    const BallState next = step(s, h, bounced);
    if (cov != nullptr) {
      Mat9 f;
      if (!bounced) {
        BallState mid;
        mid.v = 0.5 * (s.v + next.v);
        mid.w = s.w;
        f = flight_transition(scene_.ball, mid, h);
      } else {
        // Through the bounce: central differences of the whole step, one-sided
        // where a perturbed ball would not bounce within the step (the bounce
        // at the step's end), the flight's where neither would.
        const Vec9 x0 = to_vec(s);
        const Vec9 x1 = to_vec(next);
        const Mat9 flight = flight_transition(scene_.ball, s, h);
        for (int k = 0; k < kBallStates; ++k) {
          const double eps = k < kVelocityAt ? kPosEps : k < kSpinAt ? kVelEps : kSpinEps;
          Vec9 xp = x0, xm = x0;
          xp(k) += eps;
          xm(k) -= eps;
          bool bp = false, bm = false;
          const Vec9 yp = to_vec(step(from_vec(xp), h, bp));
          const Vec9 ym = to_vec(step(from_vec(xm), h, bm));
          if (bp && bm) {
            f.col(k) = (yp - ym) / (2.0 * eps);
          } else if (bp) {
            f.col(k) = (yp - x1) / eps;
          } else if (bm) {
            f.col(k) = (x1 - ym) / eps;
          } else {
            f.col(k) = flight.col(k);
          }
        }
      }
      *cov = f * *cov * f.transpose();
      add_process_noise(*cov, h, config_.accel_noise_psd, config_.spin_noise_psd);
      if (bounced) {
        const double sv2 = config_.bounce_velocity_sigma_m_s * config_.bounce_velocity_sigma_m_s;
        const double sw2 = config_.bounce_spin_sigma_rad_s * config_.bounce_spin_sigma_rad_s;
        for (int k = 0; k < 3; ++k) {
          (*cov)(3 + k, 3 + k) += sv2;
          (*cov)(kSpinAt + k, kSpinAt + k) += sw2;
        }
      }
      symmetrise(*cov);
    }
    s = next;
  }
}

BallState BallEstimator::predict(double t_s, Mat9* cov) const {
  BallState s = state_;
  if (cov != nullptr) *cov = cov_;
  propagate(s, cov, t_s - t_s_);
  return s;
}

bool BallEstimator::update_stereo(const Vec3& z, const Mat3& r) {
  const Vec3 y = z - state_.p;
  const Mat3 s = cov_.block<3, 3>(0, 0) + r;
  const Eigen::LLT<Mat3> llt(s);
  if (llt.info() != Eigen::Success) return false;
  const double d2 = y.dot(llt.solve(y));
  if (!(d2 <= config_.gate_chi2_3d)) return false;
  const Mat93 pht = cov_.block<kBallStates, 3>(0, 0);
  const Mat93 k = llt.solve(pht.transpose()).transpose();
  const Vec9 x = to_vec(state_) + k * y;
  state_ = from_vec(x);
  // Joseph form: (I - K H) P (I - K H)^T + K R K^T, H = [I 0 0].
  Mat9 ikh = Mat9::Identity();
  ikh.block<kBallStates, 3>(0, 0) -= k;
  cov_ = ikh * cov_ * ikh.transpose() + k * r * k.transpose();
  symmetrise(cov_);
  return true;
}

bool BallEstimator::update_camera(int cam, const Pixel& z) {
  const Camera& c = cameras_[static_cast<std::size_t>(cam)];
  const Result<Pixel> pr = c.project(state_.p);
  if (!pr.ok()) return false;
  // d(u, v)/dp: u = cx + f q_x / q_z, v = cy + f q_y / q_z, q = R (p - c).
  const Vec3 q = c.rotation() * (state_.p - c.centre());
  const double f = c.params().focal_px;
  Mat23 dq;
  dq << f / q.z(), 0.0, -f * q.x() / (q.z() * q.z()), 0.0, f / q.z(), -f * q.y() / (q.z() * q.z());
  const Mat23 hp = dq * c.rotation();
  Mat29 h = Mat29::Zero();
  h.block<2, 3>(0, 0) = hp;
  const Eigen::Vector2d y(z.u - pr->u, z.v - pr->v);
  const double s2 = scene_.camera_sigma_px * scene_.camera_sigma_px;
  const Eigen::Matrix2d r = s2 * Eigen::Matrix2d::Identity();
  const Mat92 pht = cov_ * h.transpose();
  const Eigen::Matrix2d s = h * pht + r;
  const Eigen::LLT<Eigen::Matrix2d> llt(s);
  if (llt.info() != Eigen::Success) return false;
  const double d2 = y.dot(llt.solve(y));
  if (!(d2 <= config_.gate_chi2_2d)) return false;
  const Mat92 k = llt.solve(pht.transpose()).transpose();
  state_ = from_vec(to_vec(state_) + k * y);
  const Mat9 ikh = Mat9::Identity() - k * h;
  cov_ = ikh * cov_ * ikh.transpose() + k * r * k.transpose();
  symmetrise(cov_);
  return true;
}

bool BallEstimator::ball_left() const {
  return state_.p.z() < config_.leave_below_z_m || state_.p.x() < config_.leave_min_x_m ||
         state_.v.x() > config_.leave_vx_m_s;
}

void BallEstimator::drop_oldest_point() {
  for (std::size_t i = 1; i < points_.size(); ++i) points_[i - 1] = points_[i];
  if (n_points_ > 0) --n_points_;
}

void BallEstimator::collect(double t_s, const Vec3& p, const Mat3& cov) {
  // Only points within the gap of the newest start a track.
  int keep = 0;
  for (int i = 0; i < n_points_; ++i) {
    if (t_s - points_[static_cast<std::size_t>(i)].t_s <= config_.gap_s) {
      points_[static_cast<std::size_t>(keep++)] = points_[static_cast<std::size_t>(i)];
    }
  }
  n_points_ = keep;
  if (n_points_ == static_cast<int>(points_.size())) drop_oldest_point();
  points_[static_cast<std::size_t>(n_points_++)] = Point{t_s, p, cov};
}

void BallEstimator::begin_track(double t_s, const Mat6& fit_cov) {
  cov_ = Mat9::Zero();
  cov_.block<kFit, kFit>(0, 0) = fit_cov;
  const double sv2 = config_.init_velocity_sigma_m_s * config_.init_velocity_sigma_m_s;
  for (int k = 0; k < 3; ++k) {
    cov_(kVelocityAt + k, kVelocityAt + k) += sv2;
    cov_(kSpinAt + k, kSpinAt + k) = config_.init_spin_sigma_rad_s(k) * config_.init_spin_sigma_rad_s(k);
  }
  t_s_ = t_s;
  last_accepted_s_ = t_s;
  tracking_ = true;
  n_points_ = 0;
  ++counters_.tracks;
}

BallEstimator::Start BallEstimator::try_start() {
  if (n_points_ < config_.init_points) return Start::kWaiting;
  const int n = n_points_;
  const Point& first = points_[0];
  const Point& last = points_[static_cast<std::size_t>(n - 1)];
  const double span = last.t_s - first.t_s;
  if (!(span > 0.0)) return Start::kWaiting;
  // The fit p(t) = p + v tau + a tau^2 / 2 (tau = t - t_last), with the drag and
  // gravity at the mean velocity and no spin, weighted by the points' covariances.
  const Vec3 a = ball_acceleration(scene_.ball, (last.p - first.p) / span, Vec3::Zero());
  Mat6 normal = Mat6::Zero();
  Vec6 rhs = Vec6::Zero();
  std::array<Mat3, 3> weight{};
  for (int i = 0; i < n; ++i) {
    const Point& pt = points_[static_cast<std::size_t>(i)];
    const Eigen::LLT<Mat3> llt(pt.cov);
    if (llt.info() != Eigen::Success) return Start::kWaiting;
    const Mat3 w = llt.solve(Mat3::Identity());
    weight[static_cast<std::size_t>(i)] = w;
    const double tau = pt.t_s - last.t_s;
    const Vec3 zi = pt.p - 0.5 * a * tau * tau;
    normal.block<3, 3>(0, 0) += w;
    normal.block<3, 3>(0, 3) += tau * w;
    normal.block<3, 3>(3, 0) += tau * w;
    normal.block<3, 3>(3, 3) += tau * tau * w;
    rhs.segment<3>(0) += w * zi;
    rhs.segment<3>(3) += tau * w * zi;
  }
  const Eigen::LLT<Mat6> nllt(normal);
  if (nllt.info() != Eigen::Success) return Start::kWaiting;
  const Vec6 fit = nllt.solve(rhs);
  const Mat6 fit_cov = nllt.solve(Mat6::Identity());
  double chi2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const Point& pt = points_[static_cast<std::size_t>(i)];
    const double tau = pt.t_s - last.t_s;
    const Vec3 r = pt.p - fit.segment<3>(0) - tau * fit.segment<3>(3) - 0.5 * a * tau * tau;
    chi2 += r.dot(weight[static_cast<std::size_t>(i)] * r);
  }
  BallState s;
  s.p = fit.segment<3>(0);
  s.v = fit.segment<3>(3);
  if (n == 3 && !(chi2 <= config_.gate_chi2_3d)) {
    // Not one ball's flight: the oldest point goes, the others wait for the next.
    drop_oldest_point();
    return Start::kNotOneFlight;
  }
  state_ = s;
  if (ball_left()) {
    // A ball going away (or gone) starts no track.
    drop_oldest_point();
    return Start::kGoingAway;
  }
  begin_track(last.t_s, fit_cov);
  return Start::kStarted;
}

void BallEstimator::collect_and_start(double t, const Vec3& z, const Mat3& r) {
  collect(t, z, r);
  switch (try_start()) {
    case Start::kStarted: last_ = UpdateOutcome::kStarted; break;
    case Start::kWaiting: last_ = UpdateOutcome::kCollecting; break;
    case Start::kNotOneFlight:
      ++counters_.init_rejected;
      last_ = UpdateOutcome::kIgnored;
      break;
    case Start::kGoingAway:
      ++counters_.ignored;
      last_ = UpdateOutcome::kIgnored;
      break;
  }
}

bool BallEstimator::measure(const Detection& d, const Vec3& z, const Mat3& r, bool& one) {
  bool used = false;
  one = false;
  if (d.seen[0] && d.seen[1]) {
    used = update_stereo(z, r);
    if (!used) {
      // One view may be a false detection: use the other if exactly one passes.
      const BallState s0 = state_;
      const Mat9 p0 = cov_;
      const bool a = update_camera(0, d.px[0]);
      const BallState sa = state_;
      const Mat9 pa = cov_;
      state_ = s0;
      cov_ = p0;
      const bool b = update_camera(1, d.px[1]);
      if (a && b) {
        state_ = s0;  // both pass alone but not together: trust neither
        cov_ = p0;
      } else if (a) {
        state_ = sa;
        cov_ = pa;
      }
      used = a != b;
      one = used;
      if (used) ++counters_.view_rejected;
    }
  } else {
    used = update_camera(d.seen[0] ? 0 : 1, d.px[d.seen[0] ? 0 : 1]);
    one = used;
  }
  return used;
}

bool BallEstimator::stale(double t) const {
  if (tracking_) return !(t > t_s_);
  return n_points_ > 0 && !(t > points_[static_cast<std::size_t>(n_points_ - 1)].t_s);
}

Result<void> BallEstimator::update(const Detection& d) {
  if (!configured_) return make_error(Status::kNotReady, "ball estimator: not configured");
  const auto malformed = [this](const char* what) {
    ++counters_.malformed;
    last_ = UpdateOutcome::kMalformed;
    return Error{Status::kMalformed, 0, what, 0.0, 0.0};
  };
  if (!std::isfinite(d.t_exposure_s)) return malformed("the detection's time stamp is not finite");
  if (d.seen[0] && !finite(d.px[0])) return malformed("camera 1's pixel is not finite");
  if (d.seen[1] && !finite(d.px[1])) return malformed("camera 2's pixel is not finite");
  const double t = d.t_exposure_s;
  if (!d.seen[0] && !d.seen[1]) {
    ++counters_.dropouts;
    last_ = UpdateOutcome::kDropout;
    return {};
  }
  if (stale(t)) {
    ++counters_.stale;
    last_ = UpdateOutcome::kStale;
    return {};
  }
  if (tracking_ && t - last_accepted_s_ > config_.gap_s) drop_track();

  const bool stereo = d.seen[0] && d.seen[1];
  Vec3 z = Vec3::Zero();
  Mat3 r = Mat3::Zero();
  if (stereo) {
    const Result<void> tri = triangulate_with_covariance(d.px[0], d.px[1], z, r);
    if (!tri.ok()) return malformed(tri.error().what);
  }

  if (!tracking_) {
    if (stereo) {
      collect_and_start(t, z, r);
    } else {
      ++counters_.ignored;
      last_ = UpdateOutcome::kIgnored;
    }
    return {};
  }

  propagate(state_, &cov_, t - t_s_);
  t_s_ = t;
  bool one = false;
  const bool used = measure(d, z, r, one);
  if (!used) {
    ++counters_.rejected;
    last_ = UpdateOutcome::kRejected;
    return {};
  }
  ++counters_.updates;
  if (one) ++counters_.one_camera;
  last_accepted_s_ = t;
  last_ = one ? UpdateOutcome::kUpdatedOneCamera : UpdateOutcome::kUpdated;
  if (ball_left()) {
    drop_track();
    last_ = UpdateOutcome::kLeft;
  }
  return {};
}

}  // namespace robotenis::game
