// The ball estimator (SPEC section 10): an extended Kalman filter on the
// ball's state x = (p, v, w) in the table frame T (position, velocity, spin;
// 9 states), fed by the camera pair's detections.
//
// Prediction: the flight model of ball.hpp (gravity, drag, Magnus; the spin
// constant in flight) in steps of at most `max_step_s`, with the table's
// bounce (contact() where the ball reaches the surface over the table). The
// covariance goes through the step's Jacobian: analytic for a flight step
// (the flight's linearisation at the step's midpoint, its transition to third
// order), by central finite differences through the step where the ball
// bounces (which takes the bounce's change of time and of spin into account).
// Process noise: white acceleration noise on (p, v), a random walk of the
// spin, and an extra variance of v and w at each bounce (the contact model's
// own uncertainty).
//
// Measurement, at the exposure's time stamp: seen by both cameras, the
// triangulated point, its covariance the pixel noise (GameScene::
// camera_sigma_px) through the triangulation's Jacobian (central differences
// in the four pixel coordinates); seen by one camera, that pixel through
// Camera::project's Jacobian; seen by none, nothing (a dropout). A detection
// whose squared Mahalanobis distance exceeds the gate is refused; a stereo
// detection refused as a whole is tried camera by camera, and is used as a
// one-camera update when exactly one of its views passes (a false detection
// in one image).
//
// A track starts from the first `init_points` triangulated points within
// `gap_s`: a weighted least-squares fit of position and velocity with the
// known drag and gravity (the spin taken as 0, with a large variance); three
// points whose fit's residual fails the gate drop the oldest and wait. It is
// dropped when no detection was accepted for `gap_s`, when the ball has left
// (its centre below `leave_below_z_m`, X below `leave_min_x_m`, or moving
// towards the opponent faster than `leave_vx_m_s`, as after the robot's hit;
// a track never starts on such a ball), or by reset().
//
// Cost (flight steps of ball.hpp at `max_step_s` = 2 ms, counted): an update
// 5 ms after the last is 3 flight steps, 3 9x9 transitions (analytic) and 8
// triangulations (the point's covariance); one whose interval holds a bounce
// is ~460 flight steps (the bounce's bisection, ~24, and its 18 central
// differences). predict() over 0.5 s with a bounce: 273 flight steps for the
// state alone, 705 with the covariance (plus 250 9x9 transitions).
//
// Allocation-free, no exceptions, no OS; one owner (not thread-safe).
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "core/status.hpp"
#include "game/ball.hpp"
#include "game/camera.hpp"
#include "game/detection.hpp"
#include "game/scene.hpp"

namespace robotenis::game {

/// The state's size and the offsets of its velocity and spin: x = (p, v, w).
inline constexpr int kBallStates = 9;
inline constexpr int kVelocityAt = 3;
inline constexpr int kSpinAt = 6;
using Mat9 = Eigen::Matrix<double, kBallStates, kBallStates>;
using Vec9 = Eigen::Matrix<double, kBallStates, 1>;

// The defaults below are tuned on the simulated serves of SPEC 10 (tests/test_ball_estimator.cpp).
// NOLINTBEGIN(readability-magic-numbers)

struct BallEstimatorConfig {
  /// The longest integration step of the prediction, in (0, 0.002]. [s]
  double max_step_s = 0.002;
  /// Power spectral density of the white acceleration noise on each axis. [m^2/s^3]
  double accel_noise_psd = 0.0002;
  /// Power spectral density of the spin's random walk on each axis. [rad^2/s^3]
  double spin_noise_psd = 0.1;
  /// Extra standard deviation of the velocity and the spin after a bounce. [m/s], [rad/s]
  double bounce_velocity_sigma_m_s = 0.002;
  double bounce_spin_sigma_rad_s = 1.0;
  /// Initial standard deviation added to the fitted velocity (the unknown spin's Magnus
  /// acceleration over the first points). [m/s]
  double init_velocity_sigma_m_s = 0.05;
  /// Initial standard deviation of the spin about X, Y and Z: the spread of the serves
  /// (SPEC 10 draws Y in U[-30, 30] rev/s, Z in U[-10, 10] rev/s; about X, along the
  /// flight, a serve has little spin and the flight hardly shows it). [rad/s]
  Vec3 init_spin_sigma_rad_s{4.0, 110.0, 40.0};
  /// Triangulated points that start a track: 2 or 3.
  int init_points = 3;
  /// Gates on the squared Mahalanobis distance of a stereo point (3 DOF) and of a
  /// one-camera pixel (2 DOF). The defaults are the chi-square 99.9 % points.
  double gate_chi2_3d = 16.27;
  double gate_chi2_2d = 13.82;
  /// The track is dropped when no detection was accepted for this long. [s]
  double gap_s = 0.1;
  /// The ball has left: its centre below this height (past the table's end) [m],
  /// behind this X (past the robot) [m], or moving towards the opponent faster than
  /// this (returned) [m/s].
  double leave_below_z_m = 0.0;
  double leave_min_x_m = -2.2;
  double leave_vx_m_s = 0.5;

  /// @retval kInvalidArgument  a field out of its domain; Error::what names the field
  ///                           and its domain, value and limit are the offending number
  ///                           and the bound
  Result<void> validate() const;
};
// NOLINTEND(readability-magic-numbers)

/// What the last update() did with its detection.
enum class UpdateOutcome : std::uint8_t {
  kNone = 0,          // no update yet
  kUpdated,           // a stereo update
  kUpdatedOneCamera,  // a one-camera update (one view only, or the other refused)
  kRejected,          // refused by the gate (the estimate is predicted to its time)
  kStale,             // not later than the estimate: ignored
  kDropout,           // seen by neither camera
  kCollecting,        // kept for the start of a track
  kStarted,           // a track started with it
  kIgnored,           // no track and not usable to start one (one camera, a ball going away)
  kLeft,              // used, and the ball has left: the track is dropped
  kMalformed,         // refused as malformed (update() returned the error)
};

const char* to_string(UpdateOutcome o);

struct BallEstimatorCounters {
  std::uint32_t updates = 0;        // measurement updates applied (stereo and one-camera)
  std::uint32_t one_camera = 0;     // of them, one-camera updates
  std::uint32_t rejected = 0;       // detections refused by the gate
  std::uint32_t view_rejected = 0;  // a view refused while the other camera's was used
  std::uint32_t init_rejected = 0;  // starting points that failed the fit's gate
  std::uint32_t stale = 0;          // detections older than the estimate
  std::uint32_t dropouts = 0;       // detections seen by neither camera
  std::uint32_t ignored = 0;        // detections with no track that could not start one
  std::uint32_t malformed = 0;      // detections update() refused
  std::uint32_t tracks = 0;         // tracks started
  std::uint32_t resets = 0;         // tracks dropped (gap, ball left, reset())
};

class BallEstimator {
 public:
  /// Takes the scene (ball, table, cameras, pixel noise) and the filter's settings;
  /// drops any track and zeroes the counters.
  /// @retval kInvalidArgument  a bad config field (see BallEstimatorConfig::validate), a
  ///                           camera Camera::make refuses, or camera_sigma_px not > 0
  Result<void> configure(const GameScene& scene, const BallEstimatorConfig& config);

  /// Uses one detection at its exposure time (last_outcome() says how).
  /// Detections must come in time order: one not later than the estimate is
  /// ignored (counted as stale). A gate refusal, a dropout or a detection that
  /// cannot start a track are not errors.
  /// @retval kNotReady   configure() has not succeeded
  /// @retval kMalformed  a non-finite time stamp or pixel of a seen view (Error::what says
  ///                     which), or two views whose rays do not meet (parallel)
  Result<void> update(const Detection& d);

  /// Drops the track when no detection was accepted since `now_s - gap_s`
  /// (the game calls it at its own rate). Returns whether it dropped it now.
  bool expire(double now_s);

  /// Starts a track at `t_s` from a known state and covariance (a caller that
  /// knows the launch, the tests); drops a running one (counted as a reset).
  /// @retval kNotReady        not configured
  /// @retval kInvalidArgument  a non-finite time, state or covariance
  Result<void> start(double t_s, const BallState& s, const Mat9& cov);

  /// Drops the track and the points collected for the next one (counted as a
  /// reset if a track was running). Keeps the configuration and the counters.
  void reset();

  bool tracking() const { return tracking_; }
  /// The time of the estimate (the last detection used or refused by the gate). [s]
  double time_s() const { return t_s_; }
  /// The estimate at time_s(); meaningful while tracking().
  const BallState& state() const { return state_; }
  /// Its covariance, in the order (p, v, w).
  const Mat9& covariance() const { return cov_; }
  /// The estimate's state at `t_s` (the flight with the table's bounces), and its
  /// covariance in `cov` if given; the filter is not changed. A time not later
  /// than time_s() gives the estimate itself.
  BallState predict(double t_s, Mat9* cov = nullptr) const;

  const BallEstimatorCounters& counters() const { return counters_; }
  UpdateOutcome last_outcome() const { return last_; }
  const BallEstimatorConfig& config() const { return config_; }
  bool configured() const { return configured_; }

  /// The triangulated point of two views and its covariance (pixel noise
  /// camera_sigma_px through the triangulation). Exposed for the tests and the log.
  /// @retval kNotReady   not configured
  /// @retval kMalformed  a non-finite pixel, or parallel rays
  Result<void> triangulate_with_covariance(const Pixel& a, const Pixel& b, Vec3& p_T, Mat3& cov) const;

 private:
  struct Point {
    double t_s = 0.0;
    Vec3 p = Vec3::Zero();
    Mat3 cov = Mat3::Zero();
  };

  void drop_track();
  enum class Start : std::uint8_t { kStarted, kWaiting, kNotOneFlight, kGoingAway };
  void drop_oldest_point();
  void collect(double t_s, const Vec3& p, const Mat3& cov);
  Start try_start();
  void begin_track(double t_s, const Eigen::Matrix<double, 6, 6>& fit_cov);  // NOLINT(readability-magic-numbers)
  void collect_and_start(double t_s, const Vec3& z, const Mat3& r);
  /// The measurement update of a tracked detection; `one` says whether it used one view.
  bool measure(const Detection& d, const Vec3& z, const Mat3& r, bool& one);
  /// One step of the model over `h` (flight with the table's bounces); `bounced`
  /// says whether the ball touched the table in it.
  BallState step(const BallState& s, double h, bool& bounced) const;
  /// Propagates the state (and the covariance, if given) over `dt`.
  void propagate(BallState& s, Mat9* cov, double dt) const;
  bool update_stereo(const Vec3& z, const Mat3& r);
  bool update_camera(int cam, const Pixel& z);
  bool ball_left() const;
  /// Whether a detection at `t_s` is not later than the estimate (or the last point collected).
  bool stale(double t_s) const;

  GameScene scene_{};
  BallEstimatorConfig config_{};
  std::array<Camera, 2> cameras_{};
  bool configured_ = false;

  bool tracking_ = false;
  double t_s_ = 0.0;
  double last_accepted_s_ = 0.0;
  BallState state_{};
  Mat9 cov_ = Mat9::Zero();

  std::array<Point, 3> points_{};
  int n_points_ = 0;

  BallEstimatorCounters counters_{};
  UpdateOutcome last_ = UpdateOutcome::kNone;
};

}  // namespace robotenis::game
