// The control law checked against hand computations of each form, its
// clamping and its handling of non-finite input, and in a closed loop with the
// drive model of seed eq. (10) on a pure inertia: the velocity feed-forward
// form tracks, the literal eq. (11) lags by alpha_dot_d / Kp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <Eigen/Core>

#include "control/control_law.hpp"
#include "core/status.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "params/robot_params.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::ControlForm;
using robotenis::ControlGains;
using robotenis::ControlInput;
using robotenis::ControlLaw;
using robotenis::ControlOutput;
using robotenis::DynamicsModel;
using robotenis::Result;
using robotenis::Status;
using robotenis::Vec3;

namespace {

#define CHECK_STATUS(expected, actual) STRCMP_EQUAL(robotenis::to_string(expected), robotenis::to_string(actual))

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

ControlLaw make_law(ControlForm form, double kp, double kd) {
  ControlGains g;
  g.form = form;
  g.kp_per_s = kp;
  g.kd = kd;
  robotenis::DriveParams drive;
  drive.velocity_gain_Nms_per_rad = 30.0;
  drive.velocity_limit_rad_s = 15.0;
  const Result<ControlLaw> law = ControlLaw::make(g, drive);
  CHECK(law.ok());
  return *law;
}

std::string message(const robotenis::Error& e) {
  char buf[256];
  return std::string(robotenis::format_error(e, "gain", buf, sizeof buf));
}

// The hand-computed case: Kp = 60 1/s, Kd = 0.5, K_V = 30 N m s/rad.
ControlInput hand_input() {
  ControlInput in;
  in.alpha_d_rad = Vec3(0.10, 0.20, -0.10);
  in.alpha_rad = Vec3(0.09, 0.21, -0.10);
  in.alpha_dot_d_rad_s = Vec3(1.0, -2.0, 0.5);
  in.alpha_dot_ff_rad_s = in.alpha_dot_d_rad_s;  // no delay to compensate in the hand case
  in.alpha_dot_rad_s = Vec3(0.8, -1.9, 0.4);
  in.tau_d_Nm = Vec3(45.0, -15.0, 6.0);
  return in;
}

// 4-5-6-7 rest-to-rest joint motion of amplitude `amp_rad` over `dur_s`.
struct JointProfile {
  double amp_rad, dur_s;
  double pos(double t) const {
    const double u = std::clamp(t / dur_s, 0.0, 1.0);
    return amp_rad * u * u * u * u * (35.0 - 84.0 * u + 70.0 * u * u - 20.0 * u * u * u);
  }
  double vel(double t) const {
    const double u = std::clamp(t / dur_s, 0.0, 1.0);
    return amp_rad / dur_s * 140.0 * u * u * u * (1.0 - u) * (1.0 - u) * (1.0 - u);
  }
  double acc(double t) const {
    const double u = std::clamp(t / dur_s, 0.0, 1.0);
    return amp_rad / (dur_s * dur_s) * 420.0 * u * u * (1.0 - u) * (1.0 - u) * (1.0 - 2.0 * u);
  }
};

struct LoopResult {
  double max_error_rad = 0.0;
  double error_at_peak_rad = 0.0;  // at the instant of the peak desired rate
  double max_torque_Nm = 0.0;
  bool any_clamped = false;
};

// One joint: J alpha_ddot = K_V (w_ref - alpha_dot), w_ref held over each
// 1 ms period and the plant integrated exactly over it (a first-order lag in
// the rate). tau_d = J alpha_ddot_d is the exact inverse dynamics of this plant.
LoopResult run_loop(ControlForm form, double kp, const JointProfile& prof) {
  const double j = 0.1;    // kg m^2
  const double kv = 30.0;  // N m s/rad
  const double period = 0.001;
  const double tau_m = j / kv;
  const ControlLaw law = make_law(form, kp, 0.0);
  double alpha = 0.0;
  double rate = 0.0;
  LoopResult r;
  const int ticks = static_cast<int>(std::lround((prof.dur_s + 0.5) / period));
  const int peak_tick = static_cast<int>(std::lround(0.5 * prof.dur_s / period));
  for (int k = 0; k <= ticks; ++k) {
    const double t = k * period;
    const double err = prof.pos(t) - alpha;
    r.max_error_rad = std::max(r.max_error_rad, std::fabs(err));
    if (k == peak_tick) r.error_at_peak_rad = err;
    ControlInput in;
    in.alpha_d_rad = Vec3::Constant(prof.pos(t));
    in.alpha_dot_d_rad_s = Vec3::Constant(prof.vel(t));
    in.alpha_dot_ff_rad_s = in.alpha_dot_d_rad_s;
    in.tau_d_Nm = Vec3::Constant(j * prof.acc(t));
    in.alpha_rad = Vec3::Constant(alpha);
    in.alpha_dot_rad_s = Vec3::Constant(rate);
    const ControlOutput out = law.update(in);
    r.any_clamped = r.any_clamped || out.clamped[0];
    const double w_ref = out.velocity_ref_rad_s[0];
    r.max_torque_Nm = std::max(r.max_torque_Nm, std::fabs(kv * (w_ref - rate)));
    const double decay = std::exp(-period / tau_m);
    alpha += w_ref * period + (rate - w_ref) * tau_m * (1.0 - decay);
    rate = w_ref + (rate - w_ref) * decay;
  }
  return r;
}

}  // namespace

TEST_GROUP(ControlLaw){};

TEST(ControlLaw, EachFormMatchesAHandComputation) {
  // Per arm: Kp e, Kd (w_d - w), tau_d / K_V, w_d:
  //   arm 1:  0.6,  0.1,   1.5,  1.0
  //   arm 2: -0.6, -0.05, -0.5, -2.0
  //   arm 3:  0.0,  0.05,  0.2,  0.5
  struct Case {
    ControlForm form;
    Vec3 expected;
  };
  const Case cases[] = {
      {ControlForm::kFfpd, Vec3(2.2, -1.15, 0.25)},     // Kp e + Kd (w_d - w) + tau_d / K_V
      {ControlForm::kFfpdVel, Vec3(3.2, -3.15, 0.75)},  // ... + w_d
      {ControlForm::kPdVel, Vec3(1.7, -2.65, 0.55)},    // Kp e + Kd (w_d - w) + w_d
      {ControlForm::kPd, Vec3(0.7, -0.65, 0.05)},       // Kp e + Kd (w_d - w)
  };
  for (const Case& c : cases) {
    const ControlOutput out = make_law(c.form, 60.0, 0.5).update(hand_input());
    for (int i = 0; i < 3; ++i) {
      DOUBLES_EQUAL(c.expected[i], out.velocity_ref_rad_s[i], 1e-12);
      CHECK_FALSE(out.clamped[static_cast<std::size_t>(i)]);
    }
  }
}

TEST(ControlLaw, ReferenceIsClampedToTheVelocityLimit) {
  const ControlLaw law = make_law(ControlForm::kFfpd, 60.0, 0.0);
  ControlInput in;
  in.tau_d_Nm = Vec3(1000.0, -1000.0, 450.0);  // 33.3, -33.3, exactly 15 rad/s
  const ControlOutput out = law.update(in);
  DOUBLES_EQUAL(15.0, out.velocity_ref_rad_s[0], 0.0);
  DOUBLES_EQUAL(-15.0, out.velocity_ref_rad_s[1], 0.0);
  DOUBLES_EQUAL(15.0, out.velocity_ref_rad_s[2], 0.0);
  CHECK_TRUE(out.clamped[0]);
  CHECK_TRUE(out.clamped[1]);
  CHECK_FALSE(out.clamped[2]);  // on the limit, not beyond it
  // A large position error saturates the same way in every form.
  for (ControlForm f : {ControlForm::kFfpd, ControlForm::kFfpdVel, ControlForm::kPdVel, ControlForm::kPd}) {
    ControlInput big;
    big.alpha_d_rad = Vec3(1.0, -1.0, 0.1);
    const ControlOutput o = make_law(f, 60.0, 0.0).update(big);
    DOUBLES_EQUAL(15.0, o.velocity_ref_rad_s[0], 0.0);
    DOUBLES_EQUAL(-15.0, o.velocity_ref_rad_s[1], 0.0);
    DOUBLES_EQUAL(6.0, o.velocity_ref_rad_s[2], 1e-12);
    CHECK_TRUE(o.clamped[0] && o.clamped[1]);
    CHECK_FALSE(o.clamped[2]);
  }
}

TEST(ControlLaw, NonFiniteInputNeverLeavesANonFiniteReference) {
  for (ControlForm f : {ControlForm::kFfpd, ControlForm::kFfpdVel, ControlForm::kPdVel, ControlForm::kPd}) {
    const ControlLaw law = make_law(f, 60.0, 0.5);
    for (double bad : {kNaN, kInf, -kInf}) {
      for (int field = 0; field < 6; ++field) {
        ControlInput in = hand_input();
        Vec3* fields[6] = {&in.alpha_d_rad, &in.alpha_dot_d_rad_s, &in.tau_d_Nm,
                           &in.alpha_rad,   &in.alpha_dot_rad_s,   &in.alpha_dot_ff_rad_s};
        (*fields[field])[1] = bad;  // arm 2 only
        const ControlOutput out = law.update(in);
        for (int i = 0; i < 3; ++i) {
          CHECK(std::isfinite(out.velocity_ref_rad_s[i]));
          CHECK(std::fabs(out.velocity_ref_rad_s[i]) <= 15.0);
        }
        const bool no_model = f == ControlForm::kPd || f == ControlForm::kPdVel;
        const bool used = !(no_model && field == 2) &&  // the PD forms ignore tau_d
                          !((f == ControlForm::kFfpd || f == ControlForm::kPd) && field == 5);  // no w_ff there
        if (used) CHECK_TRUE(out.clamped[1]);
        // The other arms are unaffected.
        const ControlOutput clean = law.update(hand_input());
        DOUBLES_EQUAL(clean.velocity_ref_rad_s[0], out.velocity_ref_rad_s[0], 0.0);
        DOUBLES_EQUAL(clean.velocity_ref_rad_s[2], out.velocity_ref_rad_s[2], 0.0);
        CHECK_FALSE(out.clamped[0] || out.clamped[2]);
      }
    }
  }
}

TEST(ControlLaw, MakeRejectsBadGains) {
  const robotenis::DriveParams drive;
  ControlGains ok;
  CHECK(ControlLaw::make(ok, drive).ok());
  ControlGains zero = ok;
  zero.kp_per_s = 0.0;
  zero.kd = 0.0;
  CHECK(ControlLaw::make(zero, drive).ok());  // a pure feed-forward law is allowed
  struct Case {
    double ControlGains::*field;
    double value;
    const char* name;
  };
  const Case cases[] = {
      {&ControlGains::kp_per_s, -1.0, "Kp"}, {&ControlGains::kp_per_s, kNaN, "Kp"},
      {&ControlGains::kp_per_s, kInf, "Kp"}, {&ControlGains::kd, -0.1, "Kd"},
      {&ControlGains::kd, kNaN, "Kd"},
  };
  for (const Case& c : cases) {
    ControlGains g = ok;
    g.*c.field = c.value;
    const Result<ControlLaw> r = ControlLaw::make(g, drive);
    CHECK_STATUS(Status::kInvalidArgument, r.status());
    CHECK_TEXT(message(r.error()).find(c.name) != std::string::npos, message(r.error()).c_str());
  }
}

TEST(ControlLaw, MakeRejectsBadDriveParameters) {
  struct Case {
    double robotenis::DriveParams::*field;
    double value;
    const char* name;
  };
  const Case cases[] = {
      {&robotenis::DriveParams::velocity_gain_Nms_per_rad, 0.0, "K_V"},
      {&robotenis::DriveParams::velocity_gain_Nms_per_rad, -30.0, "K_V"},
      {&robotenis::DriveParams::velocity_gain_Nms_per_rad, kNaN, "K_V"},
      {&robotenis::DriveParams::velocity_limit_rad_s, 0.0, "velocity limit"},
      {&robotenis::DriveParams::velocity_limit_rad_s, -15.0, "velocity limit"},
      {&robotenis::DriveParams::velocity_limit_rad_s, kInf, "velocity limit"},
  };
  for (const Case& c : cases) {
    robotenis::DriveParams drive;
    drive.*c.field = c.value;
    const Result<ControlLaw> r = ControlLaw::make(ControlGains{}, drive);
    CHECK_STATUS(Status::kInvalidArgument, r.status());
    CHECK_TEXT(message(r.error()).find(c.name) != std::string::npos, message(r.error()).c_str());
  }
}

TEST(ControlLaw, KvAndTheLimitAreTheDrivesOwn) {
  // The drive parameters are the one owner of K_V and the velocity limit: a
  // torque feed-forward of 50 N m at K_V = 25 is 2 rad/s, clamped at 12 rad/s.
  robotenis::DriveParams drive;
  drive.velocity_gain_Nms_per_rad = 25.0;
  drive.velocity_limit_rad_s = 12.0;
  ControlGains g;
  g.form = ControlForm::kFfpd;
  const Result<ControlLaw> law = ControlLaw::make(g, drive);
  CHECK(law.ok());
  DOUBLES_EQUAL(25.0, law->velocity_gain_Nms_per_rad(), 0.0);
  DOUBLES_EQUAL(12.0, law->velocity_limit_rad_s(), 0.0);
  ControlInput in;
  in.tau_d_Nm = Vec3(50.0, 1000.0, -1000.0);
  const ControlOutput out = law->update(in);
  DOUBLES_EQUAL(2.0, out.velocity_ref_rad_s[0], 1e-15);
  DOUBLES_EQUAL(12.0, out.velocity_ref_rad_s[1], 0.0);
  DOUBLES_EQUAL(-12.0, out.velocity_ref_rad_s[2], 0.0);
  CHECK(!out.clamped[0] && out.clamped[1] && out.clamped[2]);
}

TEST(ControlLaw, ParseNames) {
  struct Form {
    const char* name;
    ControlForm form;
  };
  for (const Form& f : {Form{"ffpd", ControlForm::kFfpd}, Form{"ffpd-vel", ControlForm::kFfpdVel},
                        Form{"pd-vel", ControlForm::kPdVel}, Form{"pd", ControlForm::kPd}}) {
    ControlForm out = f.form == ControlForm::kPd ? ControlForm::kFfpd : ControlForm::kPd;
    CHECK_STATUS(Status::kOk, robotenis::parse_control_form(f.name, out));
    CHECK(out == f.form);
    STRCMP_EQUAL(f.name, robotenis::to_string(f.form));
  }
  for (const char* bad : {"", "FFPD", "ffpd_vel", "ffpd-vel ", "p", "pid"}) {
    ControlForm out = ControlForm::kPd;
    CHECK_STATUS(Status::kInvalidArgument, robotenis::parse_control_form(bad, out));
    CHECK(out == ControlForm::kPd);  // untouched
  }
  ControlForm out_form = ControlForm::kPd;
  CHECK_STATUS(Status::kInvalidArgument, robotenis::parse_control_form(nullptr, out_form));

  struct Model {
    const char* name;
    DynamicsModel model;
  };
  for (const Model& m : {Model{"full", DynamicsModel::kFull}, Model{"lumped", DynamicsModel::kLumped},
                         Model{"massless", DynamicsModel::kMassless}}) {
    DynamicsModel out = m.model == DynamicsModel::kFull ? DynamicsModel::kMassless : DynamicsModel::kFull;
    CHECK_STATUS(Status::kOk, robotenis::parse_dynamics_model(m.name, out));
    CHECK(out == m.model);
    STRCMP_EQUAL(m.name, robotenis::to_string(m.model));
  }
  for (const char* bad : {"", "Full", "rigid", "lumped ", "mass"}) {
    DynamicsModel out = DynamicsModel::kLumped;
    CHECK_STATUS(Status::kInvalidArgument, robotenis::parse_dynamics_model(bad, out));
    CHECK(out == DynamicsModel::kLumped);
  }
  DynamicsModel out_model = DynamicsModel::kLumped;
  CHECK_STATUS(Status::kInvalidArgument, robotenis::parse_dynamics_model(nullptr, out_model));
}

TEST(ControlLaw, ClosedLoopVelocityFeedForwardTracksAndLiteralFormLags) {
  // Joint motion of 1 rad in 2 s: peak rate 2.1875 / 2 rad/s at t = 1 s.
  const JointProfile prof{1.0, 2.0};
  const double kp = 60.0;
  const LoopResult vel = run_loop(ControlForm::kFfpdVel, kp, prof);
  const LoopResult lit = run_loop(ControlForm::kFfpd, kp, prof);
  const double lag = prof.vel(1.0) / kp;  // alpha_dot_d / Kp at the peak rate
  std::printf(
      "\n  control: peak-rate lag alpha_dot_d/Kp = %.5f rad; ffpd error %.5f rad (ratio %.4f), max %.5f; "
      "ffpd-vel max error %.3g rad\n",
      lag, lit.error_at_peak_rad, lit.error_at_peak_rad / lag, lit.max_error_rad, vel.max_error_rad);
  CHECK_FALSE(vel.any_clamped || lit.any_clamped);
  CHECK(vel.max_torque_Nm < 150.0 && lit.max_torque_Nm < 150.0);
  // Literal eq. (11): a lag of about alpha_dot_d / Kp, behind the motion.
  CHECK(lit.error_at_peak_rad > 0.0);
  DOUBLES_EQUAL(1.0, lit.error_at_peak_rad / lag, 0.005);  // measured 0.9988
  DOUBLES_EQUAL(1.0, lit.max_error_rad / lag, 0.005);
  // With the desired rate fed forward the error is a sampling residue.
  CHECK(vel.max_error_rad < 1e-3 * lag);  // measured 1.56e-5 rad, 8.6e-4 of the lag
  // The lag scales as 1/Kp: doubling Kp halves it.
  const LoopResult lit2 = run_loop(ControlForm::kFfpd, 2.0 * kp, prof);
  std::printf("  doubled Kp: lag ratio %.5f\n", lit2.error_at_peak_rad / lit.error_at_peak_rad);
  DOUBLES_EQUAL(0.5, lit2.error_at_peak_rad / lit.error_at_peak_rad, 0.005);
}
