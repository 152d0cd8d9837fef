// The run-time target planner, checked against what does not share its code:
// dense sampling (0.05 ms, twenty times finer than its own check) of the
// speed, acceleration and workspace box, the full inverse dynamics evaluated
// directly against the drives' limit, finite differences of the position for
// the velocity, and the plan in force compared byte by byte.
#include <cmath>
#include <random>
#include <vector>

#include "dynamics/inverse_dynamics.hpp"
#include "kinematics/kinematics.hpp"
#include "params/robot_params.hpp"
#include "planning/target_planner.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::CartesianSample;
using robotenis::DeltaKinematics;
using robotenis::DynamicsModel;
using robotenis::InverseDynamics;
using robotenis::RobotParams;
using robotenis::TargetPlan;
using robotenis::TargetPlanner;
using robotenis::TargetPlannerConfig;
using robotenis::TargetRejection;
using robotenis::TargetRequest;
using robotenis::Vec3;

namespace {

constexpr double kPeriod = 1e-3;
constexpr std::uint64_t kOrigin = 100;  // the tick of motion time 0
const Vec3 kReady(0.0, 0.0, 0.75);

TargetRequest target(double t_arrive, const Vec3& p, const Vec3& v, std::uint32_t id = 1) {
  TargetRequest r;
  r.id = id;
  r.p_m = p;
  r.t_arrive_s = t_arrive;
  r.v_m_s = v;
  return r;
}

std::uint64_t tick_at(double motion_s) {
  return kOrigin + static_cast<std::uint64_t>(std::llround(motion_s / kPeriod));
}

struct Dense {
  double speed = 0.0;
  double accel = 0.0;
  double torque = 0.0;  // largest |tau| of any drive, full model
  double outside_m = 0.0;
};

// The plan sampled every 0.05 ms with its inverse dynamics.
Dense dense(const TargetPlan& plan, const RobotParams& params) {
  const DeltaKinematics kin(params);
  const InverseDynamics dyn(params, DynamicsModel::kFull);
  Dense d;
  constexpr double kStep = 5e-5;
  const int n = static_cast<int>(std::ceil(plan.duration_s() / kStep));
  for (int i = 0; i <= n; ++i) {
    const CartesianSample s = plan.eval(std::fmin(i * kStep, plan.duration_s()), 0);
    d.speed = std::fmax(d.speed, s.v_m_s.norm());
    d.accel = std::fmax(d.accel, s.a_m_s2.norm());
    for (int k = 0; k < 3; ++k) {
      d.outside_m = std::fmax(d.outside_m, params.limits.workspace_min_m[static_cast<std::size_t>(k)] - s.p_m[k]);
      d.outside_m = std::fmax(d.outside_m, s.p_m[k] - params.limits.workspace_max_m[static_cast<std::size_t>(k)]);
    }
    const auto r = dyn.compute(kin, s.p_m, s.v_m_s, s.a_m_s2);
    CHECK(r.ok());
    d.torque = std::fmax(d.torque, r->tau_Nm.cwiseAbs().maxCoeff());
  }
  return d;
}

// The plan sampled every 0.1 ms from its start to 0.1 s past its end.
std::vector<CartesianSample> samples_of(const TargetPlan& plan) {
  std::vector<CartesianSample> out;
  const int n = static_cast<int>(std::ceil((plan.duration_s() + 0.1) / 1e-4));
  for (int i = 0; i <= n; ++i) out.push_back(plan.eval(i * 1e-4, 0));
  return out;
}

// Equal coefficient by coefficient (exact comparison of the doubles).
bool same_bits(const CartesianSample& a, const CartesianSample& b) {
  return a.p_m == b.p_m && a.v_m_s == b.v_m_s && a.a_m_s2 == b.a_m_s2 && a.j_m_s3 == b.j_m_s3;
}

struct Fixture {
  RobotParams params{};
  TargetPlannerConfig config{};
  TargetPlanner planner;
  Fixture() : planner(params, config) { planner.begin(kReady, kOrigin); }
  explicit Fixture(const TargetPlannerConfig& c) : config(c), planner(params, c) { planner.begin(kReady, kOrigin); }
};

// A ball the robot plays: 0.3 s ahead, to the side and up, leaving at 2 m/s.
const Vec3 kHit(0.15, -0.12, 0.70);
const Vec3 kHitV(2.0, 0.0, -0.5);

}  // namespace

TEST_GROUP(TargetPlanner){};

TEST(TargetPlanner, FromRestMeetsTheTargetExactlyAndComesToRestAtTheReadyPoint) {
  Fixture f;
  const std::uint64_t k = tick_at(0.1);
  CHECK(f.planner.plan(target(0.4, kHit, kHitV), k) == TargetRejection::kNone);
  const TargetPlan& plan = f.planner.in_force();
  CHECK_EQUAL(k + 1, f.planner.in_force_start_tick());
  CHECK(plan.has_target());
  // The way there lasts from the next tick (motion time 0.101 s) to the arrival.
  DOUBLES_EQUAL(0.4 - 0.101, plan.piece(0).duration_s(), 1e-12);
  const CartesianSample at = plan.eval(plan.piece(0).duration_s(), 0);
  CHECK(((at.p_m - kHit).norm()) < 1e-12);
  CHECK(((at.v_m_s - kHitV).norm()) < 1e-10);
  CHECK(at.a_m_s2.norm() < 1e-7);
  // The velocity there, from finite differences of the position (not the polynomial's derivative).
  const double h = 1e-6;
  const double ta = plan.piece(0).duration_s();
  const Vec3 fd = (plan.eval(ta + h, 0).p_m - plan.eval(ta - h, 0).p_m) / (2.0 * h);
  CHECK(((fd - kHitV).norm()) < 1e-5);
  // At rest at the ready point at the end, and after it.
  const CartesianSample end = plan.piece(1).eval(plan.piece(1).duration_s());
  CHECK(((end.p_m - kReady).norm()) < 1e-12);
  CHECK(end.v_m_s.norm() < 1e-10);
  CHECK(end.a_m_s2.norm() < 1e-7);
  const CartesianSample after = plan.eval(plan.duration_s() + 0.5, 0);
  CHECK(after.p_m == kReady);
  CHECK(after.v_m_s.norm() == 0.0);
}

TEST(TargetPlanner, LimitsHoldAlongTheWholePlanSampledDensely) {
  Fixture f;
  CHECK(f.planner.plan(target(0.35, kHit, kHitV), tick_at(0.05)) == TargetRejection::kNone);
  const Dense d = dense(f.planner.in_force(), f.params);
  CHECK(d.speed <= f.config.v_max_m_s);
  CHECK(d.accel <= f.config.a_max_m_s2);
  DOUBLES_EQUAL(0.0, d.outside_m, 0.0);
  CHECK(d.torque <= f.config.torque_margin * f.params.drive.torque_limit_Nm);
}

TEST(TargetPlanner, SmallMovesAreAcceptedAndKeepTheLimits) {
  // A few millimetres from the ready point: the way back is short (tens of ms),
  // and must pass the same speed and acceleration check the search found it within.
  for (const double dx : {0.001, 0.005, 0.02, 0.05}) {
    Fixture f;
    const TargetRejection r = f.planner.plan(target(0.5, kReady + Vec3(dx, 0.0, 0.0), Vec3::Zero()), tick_at(0.1));
    CHECK_TEXT(r == TargetRejection::kNone, robotenis::to_string(r));
    const Dense d = dense(f.planner.in_force(), f.params);
    CHECK(d.speed <= f.config.v_max_m_s);
    CHECK(d.accel <= f.config.a_max_m_s2);
  }
}

TEST(TargetPlanner, TheWayBackIsAsShortAsTheLimitsAllow) {
  Fixture f;
  CHECK(f.planner.plan(target(0.4, kHit, kHitV), tick_at(0.1)) == TargetRejection::kNone);
  const TargetPlan& plan = f.planner.in_force();
  // The way back sampled alone: it runs into one of the limits (within the
  // search's resolution and its conservative bound) ...
  double speed = 0.0;
  double accel = 0.0;
  const double T = plan.piece(1).duration_s();
  for (int i = 0; i <= 20000; ++i) {
    const CartesianSample s = plan.piece(1).eval(T * i / 20000.0);
    speed = std::fmax(speed, s.v_m_s.norm());
    accel = std::fmax(accel, s.a_m_s2.norm());
  }
  const double use = std::fmax(speed / f.config.v_max_m_s, accel / f.config.a_max_m_s2);
  CHECK(use <= 1.0);
  CHECK(use > 0.98);  // measured: 0.994
  // ... and 5 % faster it would break one.
  const auto faster = robotenis::PolySegment::make(plan.piece(1).start_state(), plan.piece(1).end_state(), 0.95 * T);
  CHECK(faster.ok());
  const auto pk = faster->peaks(1e-4);
  CHECK(pk.speed_m_s > f.config.v_max_m_s || pk.accel_m_s2 > f.config.a_max_m_s2);
}

TEST(TargetPlanner, AReplanStartsFromTheDesiredStateOfTheNextTickWithoutAJump) {
  Fixture f;
  CHECK(f.planner.plan(target(0.4, kHit, kHitV), tick_at(0.1)) == TargetRejection::kNone);
  // Mid-way to the first target, a second one.
  const std::uint64_t k = tick_at(0.25);
  const TargetPlan old_plan = f.planner.in_force();
  const std::uint64_t old_start = f.planner.in_force_start_tick();
  const double tau_old = static_cast<double>(k + 1 - old_start) * kPeriod;
  const CartesianSample before = old_plan.eval(tau_old, 0);
  CHECK(before.v_m_s.norm() > 0.5);  // moving briskly: a jump would show
  CHECK(before.a_m_s2.norm() > 5.0);
  CHECK(f.planner.plan(target(0.5, Vec3(-0.1, 0.1, 0.8), Vec3(1.0, 0.5, 0.0), 2), k) == TargetRejection::kNone);
  CHECK_EQUAL(k + 1, f.planner.in_force_start_tick());
  const CartesianSample after = f.planner.in_force().eval(0.0, 0);
  CHECK(((after.p_m - before.p_m).norm()) < 1e-12);
  CHECK(((after.v_m_s - before.v_m_s).norm()) < 1e-10);
  CHECK(((after.a_m_s2 - before.a_m_s2).norm()) < 1e-8);
  CHECK(((after.j_m_s3 - before.j_m_s3).norm()) < 1e-5);
  const Dense d = dense(f.planner.in_force(), f.params);
  CHECK(d.speed <= f.config.v_max_m_s);
  CHECK(d.accel <= f.config.a_max_m_s2);
}

TEST(TargetPlanner, ARejectedTargetLeavesThePlanInForceBitForBit) {
  Fixture f;
  CHECK(f.planner.plan(target(0.4, kHit, kHitV), tick_at(0.1)) == TargetRejection::kNone);
  const std::vector<CartesianSample> before = samples_of(f.planner.in_force());
  const double duration = f.planner.in_force().duration_s();
  const std::uint64_t start = f.planner.in_force_start_tick();
  const TargetPlan* address = &f.planner.in_force();
  // Rejected late in the planning (the way there computed, its limits broken), and early.
  const TargetRejection late = f.planner.plan(target(0.3, Vec3(-0.25, 0.25, 0.65), Vec3::Zero(), 2), tick_at(0.2));
  CHECK(late == TargetRejection::kSpeedLimit || late == TargetRejection::kAccelLimit);
  CHECK(f.planner.plan(target(0.2, kHit, kHitV, 3), tick_at(0.3)) == TargetRejection::kNotInFuture);
  CHECK(address == &f.planner.in_force());
  CHECK_EQUAL(start, f.planner.in_force_start_tick());
  // Every sample of the plan in force the same to the last bit, and its length.
  const std::vector<CartesianSample> after = samples_of(f.planner.in_force());
  CHECK_EQUAL(before.size(), after.size());
  for (std::size_t i = 0; i < before.size(); ++i) CHECK_TEXT(same_bits(before[i], after[i]), "a sample changed");
  CHECK(duration == f.planner.in_force().duration_s());
}

TEST(TargetPlanner, EachRejectionHasItsReason) {
  Fixture f;
  const std::uint64_t k = tick_at(0.2);
  const double now = 0.2;
  CHECK(f.planner.plan(target(now - 0.05, kHit, Vec3::Zero()), k) == TargetRejection::kNotInFuture);
  CHECK(f.planner.plan(target(now, kHit, Vec3::Zero()), k) == TargetRejection::kNotInFuture);
  // The minimum lead is 2 ticks: one tick ahead is too soon, two is not (it fails the limits instead).
  CHECK(f.planner.plan(target(now + kPeriod, kReady, Vec3::Zero()), k) == TargetRejection::kTooSoon);
  CHECK(f.planner.plan(target(now + 2 * kPeriod, kReady + Vec3(0.001, 0, 0), Vec3::Zero()), k) !=
        TargetRejection::kTooSoon);
  CHECK(f.planner.plan(target(now + 2.5, kHit, Vec3::Zero()), k) == TargetRejection::kTooFar);
  CHECK(f.planner.plan(target(now + 0.3, Vec3(0.0, 0.0, 1.2), Vec3::Zero()), k) == TargetRejection::kOutsideWorkspace);
  CHECK(f.planner.plan(target(now + 0.3, kHit, Vec3(5.0, 0.0, 0.0)), k) == TargetRejection::kSpeedLimit);
  // 50 mm in 50 ms from rest: 2.2 m/s at most, but 150 m/s^2.
  CHECK(f.planner.plan(target(now + 0.05, kReady + Vec3(0.05, 0.0, 0.0), Vec3::Zero()), k) ==
        TargetRejection::kAccelLimit);
  CHECK(f.planner.plan(target(std::nan(""), kHit, Vec3::Zero()), k) == TargetRejection::kInvalid);
  // The way back leaves the box: a target on the floor of the box, leaving it downwards fast.
  CHECK(f.planner.plan(target(now + 0.4, Vec3(0.0, 0.0, 0.895), Vec3(0.0, 0.0, 2.5)), k) ==
        TargetRejection::kOutsideWorkspace);
  // Nothing of this was accepted: still resting at the ready point.
  CHECK(!f.planner.in_force().has_target());
}

TEST(TargetPlanner, ATargetNeedingMoreTorqueThanAllowedIsRefusedAsADriveLimit) {
  TargetPlannerConfig c;
  c.torque_margin = 0.3;  // 45 N m: a brisk target needs more (the same target passes at 0.9 above)
  Fixture f(c);
  CHECK(f.planner.plan(target(0.35, kHit, kHitV), tick_at(0.05)) == TargetRejection::kDriveLimit);
  CHECK(robotenis::Status::kDriveLimit == f.planner.last_error().code);
  CHECK(f.planner.last_error().value > 0.3 * f.params.drive.torque_limit_Nm);
}

TEST(TargetPlanner, EveryAcceptedPlanOfARandomStreamKeepsEveryLimitSampledDensely) {
  // Random targets over the workspace box, with random velocities, each decided
  // 90 ms after the one before (from rest, in flight, on the way back): whatever
  // the planner accepts keeps the limits at every 0.05 ms, and the torque, the
  // full model evaluated directly, within the allowed share of the drives'.
  Fixture f;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-0.28, 0.28), uz(0.62, 0.88), uv(-2.5, 2.5), ut(0.12, 0.5);
  std::uint64_t tick = kOrigin;
  int accepted = 0;
  int rejected = 0;
  Dense worst;
  for (int i = 0; i < 120; ++i) {
    const Vec3 p(ux(rng), ux(rng), uz(rng));
    const Vec3 v(uv(rng), uv(rng), 0.5 * uv(rng));
    const double t = f.planner.motion_time_s(tick) + ut(rng);
    if (f.planner.plan(target(t, p, v, static_cast<std::uint32_t>(i)), tick) == TargetRejection::kNone) {
      ++accepted;
      const Dense d = dense(f.planner.in_force(), f.params);
      worst.speed = std::fmax(worst.speed, d.speed);
      worst.accel = std::fmax(worst.accel, d.accel);
      worst.torque = std::fmax(worst.torque, d.torque);
      worst.outside_m = std::fmax(worst.outside_m, d.outside_m);
    } else {
      ++rejected;
    }
    tick += 90;
  }
  printf("\nrandom stream: %d accepted, %d rejected; worst %.3f m/s, %.2f m/s^2, %.2f N m, %.4f mm outside\n", accepted,
         rejected, worst.speed, worst.accel, worst.torque, 1000 * worst.outside_m);
  CHECK(accepted >= 20);  // enough to say something ...
  CHECK(rejected >= 20);  // ... and the limits bind
  CHECK(worst.speed <= f.config.v_max_m_s);
  CHECK(worst.accel <= f.config.a_max_m_s2);
  CHECK(worst.torque <= f.config.torque_margin * f.params.drive.torque_limit_Nm);
  DOUBLES_EQUAL(0.0, worst.outside_m, 0.0);
}

TEST(TargetPlanner, ConfigurationIsChecked) {
  TargetPlannerConfig c;
  CHECK(robotenis::validate(c).ok());
  c.min_lead_ticks = 0;
  CHECK(!robotenis::validate(c).ok());
  c = TargetPlannerConfig{};
  c.horizon_s = -1.0;
  CHECK(!robotenis::validate(c).ok());
  c = TargetPlannerConfig{};
  c.a_max_m_s2 = std::nan("");
  CHECK(!robotenis::validate(c).ok());
}
