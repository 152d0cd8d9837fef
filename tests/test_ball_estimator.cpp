// The ball estimator on simulated serves: true flights of ball.hpp's model
// (a serve from the launcher at X = 1.6, Z = 0.25 to a bounce on the robot's
// half, drag, spin about Y and Z, the table's bounce) at a fine step, seen by
// the two cameras at 200 Hz with seeded Gaussian pixel noise and dropouts.
// Checks: the triangulation of exact projections and its covariance against
// the scatter of noisy ones; the covariance prediction through a bounce
// against a Monte Carlo of the flight; the filter's convergence, its
// consistency (NEES within the chi-square 95 % bounds of a Monte Carlo of 50
// serves), through the bounce, the spin's estimate, one- and two-camera
// dropouts, the gate, the gap, the ball leaving after a hit, the prediction
// 100 ms ahead, and no allocation in update() and predict().
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "core/status.hpp"
#include "game/ball.hpp"
#include "game/ball_estimator.hpp"
#include "game/camera.hpp"
#include "game/detection.hpp"
#include "game/scene.hpp"
#include "support/alloc_counter.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::Mat3;
using robotenis::Result;
using robotenis::Status;
using robotenis::Vec3;
using robotenis::game::BallEstimator;
using robotenis::game::BallEstimatorConfig;
using robotenis::game::BallState;
using robotenis::game::Camera;
using robotenis::game::Detection;
using robotenis::game::GameScene;
using robotenis::game::Mat9;
using robotenis::game::Pixel;
using robotenis::game::UpdateOutcome;
using robotenis::game::Vec9;

namespace {

#define CHECK_STATUS(expected, actual) STRCMP_EQUAL(robotenis::to_string(expected), robotenis::to_string(actual))

constexpr double kPi = 3.14159265358979323846;
constexpr double kRev = 2.0 * kPi;  // rad per revolution
constexpr double kFrame_s = 0.005;  // 200 Hz
constexpr double kTruthStep_s = 1e-4;
constexpr double kReachX_m = -1.4;
constexpr int kRuns = 50;

// Gaussian numbers by Box-Muller from the generator's raw output (the
// standard library's distributions differ between implementations).
class Noise {
 public:
  explicit Noise(std::uint64_t seed) : rng_(seed) {}
  double uniform() { return static_cast<double>(rng_() >> 11U) * 0x1.0p-53; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(kRev * u2);
    has_spare_ = true;
    return r * std::cos(kRev * u2);
  }

 private:
  std::mt19937_64 rng_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

struct Serve {
  double y0_m, bounce_x_m, bounce_y_m, flight_s, spin_y_rev_s, spin_z_rev_s;
  double spin_x_rev_s = 0.0;
};

// The launch velocity that takes the ball from the launcher to the bounce point
// in the flight time (shooting on the flight model); false if it hits the net
// or the table before.
bool launch(const GameScene& sc, const Serve& sv, BallState& s0) {
  s0.p = Vec3(1.6, sv.y0_m, 0.25);
  s0.w = Vec3(sv.spin_x_rev_s * kRev, sv.spin_y_rev_s * kRev, sv.spin_z_rev_s * kRev);
  const Vec3 target(sv.bounce_x_m, sv.bounce_y_m, sc.ball.radius_m);
  s0.v = (target - s0.p) / sv.flight_s + Vec3(0.0, 0.0, 0.5 * sc.ball.gravity_mps2 * sv.flight_s);
  for (int i = 0; i < 40; ++i) {
    const BallState end = robotenis::game::fly(sc.ball, s0, sv.flight_s, 1e-3);
    s0.v += (target - end.p) / sv.flight_s;
  }
  // Over the net, and the first contact at the bounce point.
  BallState s = s0;
  for (double t = 0.0; t < sv.flight_s - 1e-3; t += 1e-3) {
    const BallState next = robotenis::game::flight_step(sc.ball, s, 1e-3);
    if (s.p.x() > 0.0 && next.p.x() <= 0.0 && next.p.z() < sc.table.net_height_m + sc.ball.radius_m + 0.01) {
      return false;
    }
    s = next;
  }
  double tb = -1.0;
  int bounces = 0;
  (void)robotenis::game::fly_over_table(sc, s0, sv.flight_s + 0.01, kTruthStep_s, &bounces, &tb);
  return bounces == 1 && std::fabs(tb - sv.flight_s) < 1e-4;
}

// SPEC 10's serves, with a small spin about X (the flight direction) too, as
// the estimator's prior has it: U[-1, 1] rev/s.
Serve draw_serve(Noise& n) {
  Serve s{n.uniform(-0.15, 0.15), n.uniform(-0.9, -0.5),  n.uniform(-0.2, 0.2),
          n.uniform(0.35, 0.55),  n.uniform(-30.0, 30.0), n.uniform(-10.0, 10.0)};
  s.spin_x_rev_s = n.uniform(-1.0, 1.0);
  return s;
}

struct Frame {
  double t_s = 0.0;
  BallState truth{};
  Detection det{};
};

struct Flight {
  BallState s0{};
  double t_bounce_s = -1.0;
  std::vector<Frame> frames;
  // The truth at any time from the launch (t = 0).
  BallState truth_at(const GameScene& sc, double t) const {
    std::size_t k = 0;
    while (k + 1 < frames.size() && frames[k + 1].t_s <= t) ++k;
    if (frames.empty() || t < frames[0].t_s) return robotenis::game::fly_over_table(sc, s0, t, kTruthStep_s);
    return robotenis::game::fly_over_table(sc, frames[k].truth, t - frames[k].t_s, kTruthStep_s);
  }
  // When the true ball reaches X = x (after the launch), or < 0 if never.
  double time_at_x(const GameScene& sc, double x) const {
    for (std::size_t k = 0; k + 1 < frames.size(); ++k) {
      if (frames[k].truth.p.x() > x && frames[k + 1].truth.p.x() <= x) {
        double lo = frames[k].t_s, hi = frames[k + 1].t_s;
        for (int i = 0; i < 40; ++i) {
          const double mid = 0.5 * (lo + hi);
          (truth_at(sc, mid).p.x() > x ? lo : hi) = mid;
        }
        return hi;
      }
    }
    return -1.0;
  }
};

struct Seeing {
  double sigma_px = 0.5;
  double dropout = 0.02;  // per camera and frame
};

// The serve's true flight sampled at the exposures (a random phase against the
// launch) until the ball passes X = -1.9 or falls below Z = 0.05 after its
// bounce, and the cameras' detections of it.
Flight make_flight(const GameScene& sc, const std::array<Camera, 2>& cams, Noise& n, const BallState& s0,
                   const Seeing& see) {
  Flight f;
  f.s0 = s0;
  BallState s = s0;
  double t = n.uniform(0.0, kFrame_s);
  s = robotenis::game::fly_over_table(sc, s, t, kTruthStep_s);
  for (std::uint32_t k = 0; k < 400; ++k) {
    Frame fr;
    fr.t_s = t;
    fr.truth = s;
    fr.det.frame = k;
    fr.det.t_exposure_s = t;
    for (std::size_t c = 0; c < 2; ++c) {
      const Result<Pixel> px = cams[c].project(s.p);
      const bool lost = n.uniform() < see.dropout;
      const double du = see.sigma_px * n.normal();
      const double dv = see.sigma_px * n.normal();
      fr.det.seen[c] = px.ok() && !lost;
      if (px.ok()) fr.det.px[c] = Pixel{px->u + du, px->v + dv};
    }
    f.frames.push_back(fr);
    int bounces = 0;
    double tb = -1.0;
    s = robotenis::game::fly_over_table(sc, s, kFrame_s, kTruthStep_s, &bounces, &tb);
    if (bounces > 0 && f.t_bounce_s < 0.0) f.t_bounce_s = t + tb;
    t += kFrame_s;
    if (s.p.x() < -1.9 || (f.t_bounce_s > 0.0 && s.v.z() < 0.0 && s.p.z() < 0.05)) break;
  }
  return f;
}

std::array<Camera, 2> make_cameras(const GameScene& sc) {
  std::array<Camera, 2> cams{};
  for (std::size_t c = 0; c < 2; ++c) {
    const Result<Camera> cam = Camera::make(sc.cameras[c]);
    CHECK(cam.ok());
    cams[c] = *cam;
  }
  return cams;
}

BallEstimator make_estimator(const GameScene& sc, const BallEstimatorConfig& cfg = BallEstimatorConfig{}) {
  BallEstimator e;
  const Result<void> r = e.configure(sc, cfg);
  CHECK(r.ok());
  return e;
}

Vec9 error_of(const BallState& est, const BallState& truth) {
  Vec9 e;
  e << est.p - truth.p, est.v - truth.v, est.w - truth.w;
  return e;
}

double nees(const Vec9& e, const Mat9& p, int n) {
  if (n == 3) return e.head<3>().dot(p.topLeftCorner<3, 3>().ldlt().solve(e.head<3>()));
  return e.dot(p.ldlt().solve(e));
}

// The chi-square quantile (Wilson-Hilferty) of `dof` degrees of freedom at the
// standard normal quantile z.
double chi2_quantile(double dof, double z) {
  const double a = 2.0 / (9.0 * dof);
  const double c = 1.0 - a + z * std::sqrt(a);
  return dof * c * c * c;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)))];
}

// Per frame of a flight: the filter's error against the truth and its covariance.
struct Step {
  bool tracking = false;
  Vec9 err = Vec9::Zero();
  Mat9 cov = Mat9::Identity();
  bool after_bounce = false;
};

std::vector<Step> run(BallEstimator& e, const GameScene& sc, const Flight& f) {
  std::vector<Step> out;
  for (const Frame& fr : f.frames) {
    const Result<void> r = e.update(fr.det);
    CHECK(r.ok());
    Step s;
    s.tracking = e.tracking() && e.time_s() == fr.t_s;
    s.after_bounce = f.t_bounce_s > 0.0 && fr.t_s > f.t_bounce_s;
    if (s.tracking) {
      s.err = error_of(e.state(), fr.truth);
      s.cov = e.covariance();
    }
    out.push_back(s);
  }
  (void)sc;
  return out;
}

// The Monte Carlo of kRuns serves of the default distribution, once.
struct MonteCarlo {
  GameScene sc;
  std::vector<Flight> flights;
  std::vector<std::vector<Step>> steps;
  std::vector<BallEstimator> filters;
};

const MonteCarlo& monte_carlo() {
  static MonteCarlo mc;
  if (!mc.flights.empty()) return mc;
  const std::array<Camera, 2> cams = make_cameras(mc.sc);
  Noise n(12345);
  while (static_cast<int>(mc.flights.size()) < kRuns) {
    BallState s0;
    if (!launch(mc.sc, draw_serve(n), s0)) continue;
    mc.flights.push_back(make_flight(mc.sc, cams, n, s0, Seeing{}));
    BallEstimator e = make_estimator(mc.sc);
    mc.steps.push_back(run(e, mc.sc, mc.flights.back()));
    mc.filters.push_back(e);
  }
  return mc;
}

}  // namespace

TEST_GROUP(BallEstimatorScene){};

// Exact projections of points all over the scene triangulate back to them.
TEST(BallEstimatorScene, TriangulationOfExactProjections) {
  const GameScene sc;
  const std::array<Camera, 2> cams = make_cameras(sc);
  double worst = 0.0;
  double worst_gap = 0.0;
  int n = 0;
  for (double x = -1.9; x <= 1.6; x += 0.1) {
    for (double y = -0.75; y <= 0.75; y += 0.15) {
      for (double z = 0.0; z <= 0.8; z += 0.1) {
        const Vec3 p(x, y, z);
        const Result<Pixel> a = cams[0].project(p);
        const Result<Pixel> b = cams[1].project(p);
        if (!a.ok() || !b.ok()) continue;
        const Result<robotenis::game::Triangulated> t = robotenis::game::triangulate(cams[0], *a, cams[1], *b);
        CHECK(t.ok());
        worst = std::max(worst, (t->p_T - p).norm());
        worst_gap = std::max(worst_gap, t->ray_gap_m);
        ++n;
      }
    }
  }
  std::printf("\ntriangulation: %d points seen by both cameras, worst error %.3g m, ray gap %.3g m\n", n, worst,
              worst_gap);
  CHECK(n > 1500);
  CHECK(worst < 1e-9);
  CHECK(worst_gap < 1e-9);
}

// The triangulated point's covariance is the scatter of noisy triangulations.
TEST(BallEstimatorScene, TriangulationCovarianceMatchesTheScatter) {
  const GameScene sc;
  const std::array<Camera, 2> cams = make_cameras(sc);
  const BallEstimator e = make_estimator(sc);
  Noise n(7);
  for (const Vec3& p : {Vec3(0.8, 0.1, 0.3), Vec3(-1.4, -0.2, 0.3)}) {
    const Pixel a = *cams[0].project(p);
    const Pixel b = *cams[1].project(p);
    Vec3 q;
    Mat3 r;
    CHECK(e.triangulate_with_covariance(a, b, q, r).ok());
    const int kN = 20000;
    Mat3 scatter = Mat3::Zero();
    for (int i = 0; i < kN; ++i) {
      const Pixel an{a.u + sc.camera_sigma_px * n.normal(), a.v + sc.camera_sigma_px * n.normal()};
      const Pixel bn{b.u + sc.camera_sigma_px * n.normal(), b.v + sc.camera_sigma_px * n.normal()};
      const Vec3 d = robotenis::game::triangulate(cams[0], an, cams[1], bn)->p_T - p;
      scatter += d * d.transpose() / kN;
    }
    std::printf("triangulation sigma at (%.1f, %.1f, %.1f): model %.2f %.2f %.2f mm, scatter %.2f %.2f %.2f mm\n",
                p.x(), p.y(), p.z(), 1e3 * std::sqrt(r(0, 0)), 1e3 * std::sqrt(r(1, 1)), 1e3 * std::sqrt(r(2, 2)),
                1e3 * std::sqrt(scatter(0, 0)), 1e3 * std::sqrt(scatter(1, 1)), 1e3 * std::sqrt(scatter(2, 2)));
    // 20000 samples: a variance to about 1 %; the statistic against the model.
    for (int k = 0; k < 3; ++k) DOUBLES_EQUAL(1.0, scatter(k, k) / r(k, k), 0.04);
    // And the whole matrix: the model's whitened scatter is the identity.
    const Eigen::LLT<Mat3> llt(r);
    const Mat3 l_inv = llt.matrixL().solve(Mat3::Identity());
    const Mat3 white = l_inv * scatter * l_inv.transpose();
    CHECK((white - Mat3::Identity()).cwiseAbs().maxCoeff() < 0.04);
  }
}

TEST_GROUP(BallEstimatorApi){};

TEST(BallEstimatorApi, ConfigValidationNamesTheField) {
  const auto fails = [](BallEstimatorConfig c, const char* field) {
    const Result<void> r = c.validate();
    CHECK_STATUS(Status::kInvalidArgument, r.status());
    CHECK_TEXT(std::strncmp(r.error().what, field, std::strlen(field)) == 0, r.error().what);
  };
  CHECK(BallEstimatorConfig{}.validate().ok());
  BallEstimatorConfig c;
  c.max_step_s = 0.005;
  fails(c, "max_step_s");
  c = {};
  c.accel_noise_psd = -1.0;
  fails(c, "accel_noise_psd");
  c = {};
  c.spin_noise_psd = std::numeric_limits<double>::quiet_NaN();
  fails(c, "spin_noise_psd");
  c = {};
  c.init_points = 4;
  fails(c, "init_points");
  c = {};
  c.gate_chi2_3d = 0.0;
  fails(c, "gate_chi2_3d");
  c = {};
  c.gap_s = 0.0;
  fails(c, "gap_s");
  c = {};
  c.init_spin_sigma_rad_s.y() = 0.0;
  fails(c, "init_spin_sigma_rad_s");
  c = {};
  c.leave_vx_m_s = std::numeric_limits<double>::infinity();
  fails(c, "leave_vx_m_s");

  BallEstimator e;
  GameScene sc;
  c = {};
  c.gap_s = -1.0;
  CHECK_STATUS(Status::kInvalidArgument, e.configure(sc, c).status());
  CHECK_FALSE(e.configured());
  sc.camera_sigma_px = 0.0;
  CHECK_STATUS(Status::kInvalidArgument, e.configure(sc, BallEstimatorConfig{}).status());
  sc = GameScene{};
  sc.cameras[1].look_at_T = sc.cameras[1].centre_T;
  CHECK_STATUS(Status::kInvalidArgument, e.configure(sc, BallEstimatorConfig{}).status());
}

TEST(BallEstimatorApi, RefusesWhatItCannotUse) {
  BallEstimator unconfigured;
  Detection d;
  d.seen = {true, true};
  CHECK_STATUS(Status::kNotReady, unconfigured.update(d).status());

  const GameScene sc;
  BallEstimator e = make_estimator(sc);
  d.t_exposure_s = std::numeric_limits<double>::quiet_NaN();
  CHECK_STATUS(Status::kMalformed, e.update(d).status());
  d.t_exposure_s = 0.1;
  d.px[0].u = std::numeric_limits<double>::infinity();
  const Result<void> r = e.update(d);
  CHECK_STATUS(Status::kMalformed, r.status());
  CHECK(std::strstr(r.error().what, "camera 1") != nullptr);
  d.px[0].u = 600.0;
  d.seen = {false, false};
  CHECK(e.update(d).ok());
  CHECK(e.last_outcome() == UpdateOutcome::kDropout);
  CHECK_EQUAL(2U, e.counters().malformed);
  CHECK_EQUAL(1U, e.counters().dropouts);
  CHECK_FALSE(e.tracking());
}

// The covariance predicted through the bounce (analytic flight steps, the
// bounce by finite differences) against the scatter of the flight model from
// initial states drawn from the starting covariance.
TEST(BallEstimatorApi, PredictedCovarianceThroughTheBounceMatchesTheFlights) {
  const GameScene sc;
  BallEstimatorConfig cfg;
  cfg.accel_noise_psd = 0.0;
  cfg.spin_noise_psd = 0.0;
  cfg.bounce_velocity_sigma_m_s = 0.0;
  cfg.bounce_spin_sigma_rad_s = 0.0;
  BallEstimator e = make_estimator(sc, cfg);
  BallState s0;
  s0.p = Vec3(-0.2, 0.05, 0.25);
  s0.v = Vec3(-4.5, 0.3, -1.0);
  s0.w = Vec3(0.0, -20.0 * kRev, 5.0 * kRev);
  Vec9 sig;
  sig << 0.002, 0.002, 0.002, 0.03, 0.03, 0.03, 5.0, 5.0, 5.0;
  Mat9 p0 = Mat9::Zero();
  p0.diagonal() = sig.cwiseProduct(sig);
  CHECK(e.start(0.0, s0, p0).ok());
  const double t = 0.30;
  int bounces = 0;
  (void)robotenis::game::fly_over_table(sc, s0, t, kTruthStep_s, &bounces);
  CHECK_EQUAL(1, bounces);
  Mat9 pred;
  const BallState mean = e.predict(t, &pred);
  // The estimator's 2 ms steps against the truth's 0.1 ms.
  const BallState truth = robotenis::game::fly_over_table(sc, s0, t, kTruthStep_s);
  std::printf("predict 0.3 s through a bounce: position %.3g m, velocity %.3g m/s from the fine flight\n",
              (mean.p - truth.p).norm(), (mean.v - truth.v).norm());
  CHECK((mean.p - truth.p).norm() < 1e-6);
  CHECK((mean.v - truth.v).norm() < 1e-5);
  CHECK(e.time_s() == 0.0);  // the filter unchanged
  Noise n(99);
  const int kN = 4000;
  Mat9 scatter = Mat9::Zero();
  for (int i = 0; i < kN; ++i) {
    BallState s = s0;
    Vec9 d;
    for (int k = 0; k < 9; ++k) d(k) = sig(k) * n.normal();
    s.p += d.segment<3>(0);
    s.v += d.segment<3>(3);
    s.w += d.segment<3>(6);
    const BallState end = robotenis::game::fly_over_table(sc, s, t, 1e-3);
    const Vec9 err = error_of(end, mean);
    scatter += err * err.transpose() / kN;
  }
  for (int k = 0; k < 9; ++k) {
    std::printf("  state %d: predicted sigma %.4g, scatter %.4g\n", k, std::sqrt(pred(k, k)), std::sqrt(scatter(k, k)));
    // 4000 samples: a variance to ~2 % (1 sigma); the bounce's linearisation adds a little.
    DOUBLES_EQUAL(1.0, scatter(k, k) / pred(k, k), 0.08);
  }
}

TEST_GROUP(BallEstimatorFlights){};

// The error shrinks over the first frames and is small after 20.
TEST(BallEstimatorFlights, Converges) {
  const MonteCarlo& mc = monte_carlo();
  const int frames[] = {3, 10, 20, 40, 80};
  double rms[5] = {};
  double vrms[5] = {};
  for (int i = 0; i < 5; ++i) {
    double s = 0.0, sv = 0.0;
    int n = 0;
    for (const auto& run : mc.steps) {
      const Step& st = run[static_cast<std::size_t>(frames[i])];
      if (!st.tracking) continue;
      s += st.err.head<3>().squaredNorm();
      sv += st.err.segment<3>(3).squaredNorm();
      ++n;
    }
    CHECK(n >= kRuns - 3);
    rms[i] = std::sqrt(s / n);
    vrms[i] = std::sqrt(sv / n);
    std::printf("frame %2d: position error rms %.2f mm, velocity %.3f m/s (%d runs)\n", frames[i], 1e3 * rms[i],
                vrms[i], n);
  }
  for (int i = 1; i < 5; ++i) CHECK(rms[i] < rms[i - 1]);
  CHECK(rms[2] < 1.9e-3);
  CHECK(vrms[2] < 0.055);
  CHECK(rms[4] < 0.75e-3);
}

// NEES averaged over the 50 serves: their mean over frames 10..60 (before any
// bounce) within the chi-square 95 % bounds for the position; the full state's
// (from frame 20) is reported and bounded loosely.
TEST(BallEstimatorFlights, ConsistentNees) {
  const MonteCarlo& mc = monte_carlo();
  for (int dof : {3, 9}) {
    double mean = 0.0;
    int frames = 0;
    // The full state from frame 20: before, the spin's prior (uniform serves) dominates.
    for (int frame = dof == 3 ? 5 : 20; frame <= 60; ++frame) {
      double sum = 0.0;
      int n = 0;
      for (const auto& run : mc.steps) {
        const Step& st = run[static_cast<std::size_t>(frame)];
        if (!st.tracking) continue;
        sum += nees(st.err, st.cov, dof);
        ++n;
      }
      const double lo = chi2_quantile(dof * n, -3.29) / n;
      const double hi = chi2_quantile(dof * n, 3.29) / n;
      if (frame % 10 == 0 || frame == 5) {
        std::printf("NEES (%d DOF) at frame %2d: %.2f over %d runs, 99.9 %% bounds [%.2f, %.2f]\n", dof, frame, sum / n,
                    n, lo, hi);
      }
      // Frame by frame (correlated checks): only a gross inconsistency.
      CHECK(sum / n > 0.4 * dof && sum / n < 2.0 * dof);
      if (frame >= 20 || (dof == 3 && frame >= 10)) {
        mean += sum / n;
        ++frames;
      }
    }
    mean /= frames;
    const double lo = chi2_quantile(dof * kRuns, -1.96) / kRuns;
    const double hi = chi2_quantile(dof * kRuns, 1.96) / kRuns;
    std::printf("NEES (%d DOF) over frames %d..60: %.2f, 95 %% bounds [%.2f, %.2f]\n", dof, dof == 3 ? 10 : 20, mean,
                lo, hi);
    if (dof == 3) {
      CHECK(mean > lo && mean < hi);
    } else {
      // The full state is conservative (measured 7.3 at frame 20 falling to 4.4 at frame 60:
      // the velocity's and the spin's covariance larger than their errors): a regression bound.
      CHECK(mean > 0.5 * dof && mean < 1.2 * dof);
    }
  }
}

// Through the bounce: the position's NEES over the 10 frames after it.
TEST(BallEstimatorFlights, ConsistentThroughTheBounce) {
  const MonteCarlo& mc = monte_carlo();
  double mean = 0.0;
  double worst_rms = 0.0;
  for (int after = 1; after <= 10; ++after) {
    double sum = 0.0, err2 = 0.0;
    int n = 0;
    for (const auto& run : mc.steps) {
      std::size_t k = 0;
      while (k < run.size() && !run[k].after_bounce) ++k;
      k += static_cast<std::size_t>(after - 1);
      if (k >= run.size() || !run[k].tracking) continue;
      sum += nees(run[k].err, run[k].cov, 3);
      err2 += run[k].err.head<3>().squaredNorm();
      ++n;
    }
    const double lo = chi2_quantile(3.0 * n, -3.29) / n;
    const double hi = chi2_quantile(3.0 * n, 3.29) / n;
    std::printf("frame %2d after the bounce: NEES %.2f (%d runs, 99.9 %% bounds [%.2f, %.2f]), position rms %.2f mm\n",
                after, sum / n, n, lo, hi, 1e3 * std::sqrt(err2 / n));
    CHECK(n >= kRuns - 3);
    CHECK(sum / n > lo && sum / n < hi);
    mean += sum / n / 10.0;
    worst_rms = std::max(worst_rms, std::sqrt(err2 / n));
  }
  const double lo = chi2_quantile(3.0 * kRuns, -1.96) / kRuns;
  const double hi = chi2_quantile(3.0 * kRuns, 1.96) / kRuns;
  std::printf("NEES over the 10 frames after the bounce: %.2f, 95 %% bounds [%.2f, %.2f]\n", mean, lo, hi);
  CHECK(mean > lo && mean < hi);
  CHECK(worst_rms < 0.8e-3);
}

// A strong topspin (about -Y for a ball going to -X) is found in sign and size
// before the bounce; the velocity too.
TEST(BallEstimatorFlights, FindsTheSpin) {
  const GameScene sc;
  const std::array<Camera, 2> cams = make_cameras(sc);
  Noise n(31);
  for (double spin : {-30.0, 25.0}) {
    BallState s0;
    CHECK(launch(sc, Serve{0.05, -0.7, 0.1, 0.45, spin, 5.0}, s0));
    const Flight f = make_flight(sc, cams, n, s0, Seeing{});
    BallEstimator e = make_estimator(sc);
    std::printf("spin about Y %.0f rev/s:", spin);
    for (const Frame& fr : f.frames) {
      if (fr.t_s > f.t_bounce_s) break;
      CHECK(e.update(fr.det).ok());
      if (fr.det.frame % 20 == 0 && e.tracking()) {
        std::printf(" %.1f(+-%.1f)", e.state().w.y() / kRev, std::sqrt(e.covariance()(7, 7)) / kRev);
      }
    }
    const double wy = e.state().w.y() / kRev;
    std::printf(" -> %.2f rev/s before the bounce (sigma %.2f)\n", wy, std::sqrt(e.covariance()(7, 7)) / kRev);
    CHECK(wy * spin > 0.0);
    DOUBLES_EQUAL(spin, wy, 0.1 * std::fabs(spin));
  }
}

// Camera 2 lost for 40 frames (one-camera updates), then both for 15 frames
// (75 ms, within the gap): the track holds and the error stays small.
TEST(BallEstimatorFlights, DropoutsOfOneAndBothCameras) {
  const GameScene sc;
  const std::array<Camera, 2> cams = make_cameras(sc);
  Noise n(41);
  BallState s0;
  CHECK(launch(sc, Serve{0.0, -0.7, 0.0, 0.5, -20.0, 5.0}, s0));
  Flight f = make_flight(sc, cams, n, s0, Seeing{0.5, 0.0});
  for (std::size_t k = 30; k < 70; ++k) f.frames[k].det.seen[1] = false;
  for (std::size_t k = 80; k < 95; ++k) f.frames[k].det.seen = {false, false};
  BallEstimator e = make_estimator(sc);
  double worst_one = 0.0, worst_after = 0.0, sigma_end_one = 0.0;
  for (std::size_t k = 0; k < f.frames.size(); ++k) {
    CHECK(e.update(f.frames[k].det).ok());
    const double err = (e.predict(f.frames[k].t_s).p - f.frames[k].truth.p).norm();
    if (k >= 30 && k < 70) worst_one = std::max(worst_one, err);
    if (k == 69) sigma_end_one = std::sqrt(e.covariance().topLeftCorner<3, 3>().trace());
    if (k >= 80 && k < 100) worst_after = std::max(worst_after, err);
  }
  std::printf(
      "one camera for 40 frames: worst error %.2f mm (sigma %.2f mm at its end); both lost for 15 frames: "
      "worst %.2f mm; %u one-camera updates, %u dropouts\n",
      1e3 * worst_one, 1e3 * sigma_end_one, 1e3 * worst_after, e.counters().one_camera, e.counters().dropouts);
  CHECK(e.tracking() || e.counters().resets == 1);
  CHECK_EQUAL(1U, e.counters().tracks);
  CHECK(e.counters().one_camera >= 40U);
  CHECK(e.counters().dropouts >= 15U);
  CHECK(worst_one < 3e-3);
  CHECK(worst_after < 3e-3);
}

// An outlier in both views is refused by the gate; one in one view leaves a
// one-camera update; an older detection is ignored.
TEST(BallEstimatorFlights, GateStaleAndOutliers) {
  const GameScene sc;
  const std::array<Camera, 2> cams = make_cameras(sc);
  Noise n(51);
  BallState s0;
  CHECK(launch(sc, Serve{0.0, -0.7, 0.0, 0.5, -20.0, 5.0}, s0));
  Flight f = make_flight(sc, cams, n, s0, Seeing{0.5, 0.0});
  // Frame 40: a point 30 mm off the ball in both views; frame 50: camera 1 off by 25 px.
  const Vec3 off = f.frames[40].truth.p + Vec3(0.0, 0.03, 0.0);
  f.frames[40].det.px = {*cams[0].project(off), *cams[1].project(off)};
  f.frames[50].det.px[0].u += 25.0;
  BallEstimator e = make_estimator(sc);
  for (std::size_t k = 0; k < 60; ++k) {
    CHECK(e.update(f.frames[k].det).ok());
    if (k == 40) CHECK(e.last_outcome() == UpdateOutcome::kRejected);
    if (k == 50) CHECK(e.last_outcome() == UpdateOutcome::kUpdatedOneCamera);
  }
  CHECK_EQUAL(1U, e.counters().rejected);
  CHECK_EQUAL(1U, e.counters().view_rejected);
  const double err = (e.state().p - f.frames[59].truth.p).norm();
  std::printf("after an outlier and a false view: error %.2f mm\n", 1e3 * err);
  CHECK(err < 1.5e-3);
  // The same frame again, and an older one: ignored, the estimate unchanged.
  const BallState before = e.state();
  CHECK(e.update(f.frames[59].det).ok());
  CHECK(e.last_outcome() == UpdateOutcome::kStale);
  CHECK(e.update(f.frames[30].det).ok());
  CHECK_EQUAL(2U, e.counters().stale);
  CHECK(e.state().p == before.p);
}

// Both cameras lost for longer than the gap: the track is dropped at the next
// detection (or by expire()) and a new one starts from three points.
TEST(BallEstimatorFlights, ResetAfterTheGap) {
  const GameScene sc;
  const std::array<Camera, 2> cams = make_cameras(sc);
  Noise n(61);
  BallState s0;
  CHECK(launch(sc, Serve{0.0, -0.7, 0.0, 0.5, -20.0, 5.0}, s0));
  Flight f = make_flight(sc, cams, n, s0, Seeing{0.5, 0.0});
  for (std::size_t k = 30; k < 52; ++k) f.frames[k].det.seen = {false, false};  // 110 ms
  BallEstimator e = make_estimator(sc);
  for (std::size_t k = 0; k < 52; ++k) CHECK(e.update(f.frames[k].det).ok());
  CHECK(e.tracking());
  CHECK_FALSE(e.expire(f.frames[29].t_s + 0.09));
  CHECK(e.update(f.frames[52].det).ok());
  CHECK_EQUAL(1U, e.counters().resets);
  CHECK(e.last_outcome() == UpdateOutcome::kCollecting);
  CHECK(e.update(f.frames[53].det).ok());
  CHECK(e.update(f.frames[54].det).ok());
  CHECK(e.last_outcome() == UpdateOutcome::kStarted);
  CHECK_EQUAL(2U, e.counters().tracks);
  for (std::size_t k = 55; k < 75; ++k) CHECK(e.update(f.frames[k].det).ok());
  CHECK((e.state().p - f.frames[74].truth.p).norm() < 2e-3);
  CHECK(e.expire(f.frames[74].t_s + 0.11));
  CHECK_FALSE(e.tracking());
  CHECK_EQUAL(2U, e.counters().resets);
}

// The robot's hit sends the ball back: the track is dropped and none starts on
// the ball going away.
TEST(BallEstimatorFlights, DroppedWhenTheBallGoesAway) {
  const GameScene sc;
  const std::array<Camera, 2> cams = make_cameras(sc);
  Noise n(71);
  BallState s0;
  CHECK(launch(sc, Serve{0.0, -0.7, 0.0, 0.45, -20.0, 5.0}, s0));
  const Flight f = make_flight(sc, cams, n, s0, Seeing{0.5, 0.0});
  const double t_hit = f.time_at_x(sc, -1.3);
  CHECK(t_hit > 0.0);
  BallState at_hit = f.truth_at(sc, t_hit);
  const Vec3 normal = robotenis::game::FrameParams::vector_to_table(sc.paddle.normal_B);
  at_hit = robotenis::game::contact(sc.ball, at_hit, normal, Vec3(3.0, 0.0, 0.5), sc.paddle.contact).out;
  CHECK(at_hit.v.x() > 2.0);
  BallEstimator e = make_estimator(sc);
  std::size_t k = 0;
  for (; k < f.frames.size() && f.frames[k].t_s < t_hit; ++k) CHECK(e.update(f.frames[k].det).ok());
  CHECK(e.tracking());
  // The frames after the hit: the ball on its way back.
  BallState s = robotenis::game::fly_over_table(sc, at_hit, f.frames[k].t_s - t_hit, kTruthStep_s);
  double dropped_at = -1.0;
  for (int j = 0; j < 60; ++j) {
    Detection d;
    d.t_exposure_s = f.frames[k].t_s + j * kFrame_s;
    for (std::size_t c = 0; c < 2; ++c) {
      const Result<Pixel> px = cams[c].project(s.p);
      d.seen[c] = px.ok();
      if (px.ok()) d.px[c] = Pixel{px->u + 0.5 * n.normal(), px->v + 0.5 * n.normal()};
    }
    CHECK(e.update(d).ok());
    if (!e.tracking() && dropped_at < 0.0) dropped_at = d.t_exposure_s - t_hit;
    s = robotenis::game::fly_over_table(sc, s, kFrame_s, kTruthStep_s);
  }
  std::printf("hit: the track dropped %.0f ms after it (%u rejected, %u ignored)\n", 1e3 * dropped_at,
              e.counters().rejected, e.counters().ignored);
  CHECK_FALSE(e.tracking());
  CHECK(dropped_at > 0.0 && dropped_at < 0.12);
  CHECK_EQUAL(1U, e.counters().tracks);
  CHECK(e.counters().ignored > 10U);
}

// The prediction made 100 ms before the ball reaches X = -1.4, over the 50
// serves: from the whole flight seen, and from only the last 25 frames.
TEST(BallEstimatorFlights, PredictionAhead) {
  const MonteCarlo& mc = monte_carlo();
  for (int frames : {0, 25}) {
    std::vector<double> errs;
    for (const Flight& f : mc.flights) {
      const double t_reach = f.time_at_x(mc.sc, kReachX_m);
      if (t_reach < 0.0) continue;
      const double t_pred = t_reach - 0.100;
      BallEstimator e = make_estimator(mc.sc);
      for (const Frame& fr : f.frames) {
        if (fr.t_s > t_pred) break;
        if (frames > 0 && fr.t_s < t_pred - frames * kFrame_s) continue;
        CHECK(e.update(fr.det).ok());
      }
      if (!e.tracking()) continue;
      errs.push_back((e.predict(t_reach).p - f.truth_at(mc.sc, t_reach).p).norm());
    }
    const double med = median(errs);
    const double p95 = percentile(errs, 0.95);
    std::printf("prediction 100 ms ahead of X = -1.4 (%s): median %.2f mm, p95 %.2f mm, worst %.2f mm (%zu serves)\n",
                frames == 0 ? "whole flight" : "last 25 frames", 1e3 * med, 1e3 * p95,
                1e3 * *std::max_element(errs.begin(), errs.end()), errs.size());
    CHECK(errs.size() >= static_cast<std::size_t>(kRuns - 3));
    CHECK(med < (frames == 0 ? 1.0e-3 : 6.0e-3));
  }
}

// update() and predict() do not allocate.
TEST(BallEstimatorFlights, NoAllocation) {
  const MonteCarlo& mc = monte_carlo();
  const Flight& f = mc.flights[0];
  BallEstimator e = make_estimator(mc.sc);
  Mat9 cov;
  double sink = 0.0;
  robotenis::test::AllocCounter::arm();
  for (const Frame& fr : f.frames) {
    (void)e.update(fr.det);
    sink += e.predict(fr.t_s + 0.5, &cov).p.x() + e.predict(fr.t_s + 0.3).p.y();
  }
  robotenis::test::AllocCounter::disarm();
  CHECK_EQUAL(0U, robotenis::test::AllocCounter::count());
  CHECK(std::isfinite(sink));
}
