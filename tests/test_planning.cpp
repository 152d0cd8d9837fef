// The boundary-condition segments and the pass-through planner, checked
// against what does not share their code: the closed-form 4-5-6-7 profile of
// trajectory/, finite differences of the position, and dense sampling far
// finer than the planner's own check.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "core/status.hpp"
#include "planning/pass_through.hpp"
#include "planning/poly_segment.hpp"
#include "trajectory/trajectory.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::BoundaryState;
using robotenis::CartesianSample;
using robotenis::kPiecesPerSegment;
using robotenis::PassThroughLimits;
using robotenis::plan_pass_through;
using robotenis::PlannedPiece;
using robotenis::PolySegment;
using robotenis::Result;
using robotenis::Segment;
using robotenis::SegmentPeaks;
using robotenis::Status;
using robotenis::Vec3;

namespace {

BoundaryState random_state(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto v = [&] { return Vec3(u(rng), u(rng), u(rng)); };
  return BoundaryState{v(), 4.0 * v(), 100.0 * v(), 5000.0 * v()};
}

double rel(const Vec3& a, const Vec3& b) { return (a - b).norm() / std::max(1.0, b.norm()); }

// Dense peaks at 10 us, independent of PolySegment::peaks.
void dense_peaks(const PolySegment& s, double& v_max, double& a_max) {
  v_max = 0.0;
  a_max = 0.0;
  for (double t = 0.0; t <= s.duration_s(); t += 1e-5) {
    const CartesianSample c = s.eval(t);
    v_max = std::max(v_max, c.v_m_s.norm());
    a_max = std::max(a_max, c.a_m_s2.norm());
  }
}

// The 20-segment table-tennis motion (tools/data/motion-tabletennis.csv).
const std::vector<Vec3> kTableTennis = {{0.000, 0.000, 0.750},   {0.269, -0.261, 0.659},  {-0.035, -0.065, 0.656},
                                        {0.261, 0.192, 0.728},   {-0.064, -0.196, 0.836}, {0.183, 0.035, 0.708},
                                        {-0.136, -0.136, 0.737}, {-0.104, 0.249, 0.733},  {0.079, -0.105, 0.731},
                                        {-0.074, 0.256, 0.664},  {-0.231, -0.102, 0.769}, {0.139, 0.192, 0.739},
                                        {0.012, -0.144, 0.689},  {-0.015, 0.232, 0.711},  {-0.047, -0.214, 0.820},
                                        {-0.134, 0.137, 0.746},  {0.052, -0.185, 0.796},  {0.181, 0.226, 0.755},
                                        {0.179, -0.280, 0.828},  {-0.173, -0.098, 0.704}, {0.242, 0.162, 0.748}};

}  // namespace

TEST_GROUP(PolySegment){};

TEST(PolySegment, MeetsEveryBoundaryConditionExactly) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const BoundaryState a = random_state(rng);
    const BoundaryState b = random_state(rng);
    const double T = 0.05 + 0.01 * trial;
    const Result<PolySegment> s = PolySegment::make(a, b, T);
    CHECK(s.ok());
    const CartesianSample s0 = s->eval(0.0);
    const CartesianSample s1 = s->eval(T);
    CHECK(rel(s0.p_m, a.p_m) < 1e-13 && rel(s0.v_m_s, a.v_m_s) < 1e-13);
    CHECK(rel(s0.a_m_s2, a.a_m_s2) < 1e-13 && rel(s0.j_m_s3, a.j_m_s3) < 1e-13);
    CHECK(rel(s1.p_m, b.p_m) < 1e-11 && rel(s1.v_m_s, b.v_m_s) < 1e-11);
    CHECK(rel(s1.a_m_s2, b.a_m_s2) < 1e-10 && rel(s1.j_m_s3, b.j_m_s3) < 1e-9);
    CHECK(rel(s->end(), b.p_m) < 1e-11);
  }
}

TEST(PolySegment, DerivativesAreThoseOfThePosition) {
  std::mt19937 rng(11);
  const Result<PolySegment> s = PolySegment::make(random_state(rng), random_state(rng), 0.2);
  CHECK(s.ok());
  const double h = 1e-5;
  for (double t = 0.01; t < 0.19; t += 0.017) {
    const CartesianSample m = s->eval(t - h);
    const CartesianSample c = s->eval(t);
    const CartesianSample p = s->eval(t + h);
    CHECK(((p.p_m - m.p_m) / (2 * h) - c.v_m_s).norm() < 1e-6 * std::max(1.0, c.v_m_s.norm()));
    CHECK(((p.v_m_s - m.v_m_s) / (2 * h) - c.a_m_s2).norm() < 1e-5 * std::max(1.0, c.a_m_s2.norm()));
    CHECK(((p.a_m_s2 - m.a_m_s2) / (2 * h) - c.j_m_s3).norm() < 1e-4 * std::max(1.0, c.j_m_s3.norm()));
  }
}

TEST(PolySegment, RestToRestIsTheClosedForm4567Profile) {
  const Vec3 a(0.0, 0.0, 0.75);
  const Vec3 b(-0.2, 0.2, 0.75);
  const Result<Segment> closed = Segment::make(a, b, 2.0, 39.24);
  CHECK(closed.ok());
  const Result<PolySegment> poly = PolySegment::rest_to_rest(a, b, closed->duration_s());
  CHECK(poly.ok());
  for (double t = 0.0; t <= closed->duration_s(); t += 1e-3) {
    const CartesianSample x = closed->eval(t);
    const CartesianSample y = poly->eval(t);
    CHECK((x.p_m - y.p_m).norm() < 1e-14);
    CHECK((x.v_m_s - y.v_m_s).norm() < 1e-12);
    CHECK((x.a_m_s2 - y.a_m_s2).norm() < 1e-10);
    CHECK((x.j_m_s3 - y.j_m_s3).norm() < 1e-8);
  }
}

TEST(PolySegment, PeakBoundsHoldBetweenSamplesAndStayClose) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Result<PolySegment> s = PolySegment::make(random_state(rng), random_state(rng), 0.1 + 0.02 * trial);
    CHECK(s.ok());
    const SegmentPeaks pk = s->peaks(0.5e-3);
    double v = 0.0;
    double a = 0.0;
    dense_peaks(*s, v, a);
    CHECK(pk.speed_bound_m_s >= v);
    CHECK(pk.accel_bound_m_s2 >= a);
    CHECK(pk.speed_m_s <= v * (1 + 1e-12));
    // The margin for what lies between samples is small at 0.5 ms.
    CHECK(pk.speed_bound_m_s <= 1.01 * v);
    CHECK(pk.accel_bound_m_s2 <= 1.03 * a);
  }
}

TEST(PolySegment, WithinLimitsGivesTheVerdictOfItsPeakBounds) {
  // The search's quick test stops at the first sample above a limit: its
  // verdict must be that of the bounds peaks() gives, limits just around the
  // sampled peaks and the bounds included (between them: the bound decides).
  std::mt19937 rng(11);
  int within = 0;
  int outside = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Result<PolySegment> s = PolySegment::make(random_state(rng), random_state(rng), 0.02 + 0.01 * trial);
    CHECK(s.ok());
    const double spacing = trial % 2 == 0 ? 1e-3 : s->duration_s() / 64.0;
    const SegmentPeaks pk = s->peaks(spacing);
    CHECK(pk.speed_m_s < pk.speed_bound_m_s);
    CHECK(pk.accel_m_s2 < pk.accel_bound_m_s2);
    const double v_tries[] = {0.5 * pk.speed_m_s, pk.speed_m_s, 0.5 * (pk.speed_m_s + pk.speed_bound_m_s),
                              pk.speed_bound_m_s, 2.0 * pk.speed_bound_m_s};
    const double a_tries[] = {0.5 * pk.accel_m_s2, pk.accel_m_s2, 0.5 * (pk.accel_m_s2 + pk.accel_bound_m_s2),
                              pk.accel_bound_m_s2, 2.0 * pk.accel_bound_m_s2};
    for (const double v_max : v_tries) {
      for (const double a_max : a_tries) {
        const bool expected = pk.speed_bound_m_s <= v_max && pk.accel_bound_m_s2 <= a_max;
        CHECK_EQUAL(expected, s->within_limits(spacing, v_max, a_max));
        (expected ? within : outside) += 1;
      }
    }
  }
  CHECK_EQUAL(40 * 4, within);  // the two largest of five limits on each: 2 x 2 of 25
  CHECK_EQUAL(40 * 21, outside);
}

TEST(PolySegment, RejectsBadInput) {
  BoundaryState bad;
  bad.v_m_s.x() = std::nan("");
  CHECK(PolySegment::make(bad, BoundaryState{}, 1.0).status() == Status::kInvalidArgument);
  CHECK(PolySegment::make(BoundaryState{}, BoundaryState{}, 0.0).status() == Status::kInvalidArgument);
  CHECK(PolySegment::make(BoundaryState{}, BoundaryState{}, 1e6).status() == Status::kInvalidArgument);
}

TEST_GROUP(PassThrough){std::vector<PlannedPiece> plan(const std::vector<Vec3>& w, const PassThroughLimits& lim = {}){
    std::vector<PlannedPiece> out(w.size() * kPiecesPerSegment);
const Result<int> n =
    plan_pass_through(w.data(), static_cast<int>(w.size()), lim, out.data(), static_cast<int>(out.size()));
CHECK(n.ok());
out.resize(static_cast<std::size_t>(*n));
return out;
}
}
;

TEST(PassThrough, ContinuousToTheJerkAndAtRestAtTheEnds) {
  const std::vector<PlannedPiece> p = plan(kTableTennis);
  const BoundaryState first = p.front().poly.start_state();
  const BoundaryState last = p.back().poly.end_state();
  CHECK(first.v_m_s.norm() < 1e-12 && first.a_m_s2.norm() < 1e-9);
  CHECK(last.v_m_s.norm() < 1e-9 && last.a_m_s2.norm() < 1e-6);
  for (std::size_t k = 1; k < p.size(); ++k) {
    const BoundaryState a = p[k - 1].poly.end_state();
    const BoundaryState b = p[k].poly.start_state();
    CHECK((a.p_m - b.p_m).norm() < 1e-12);
    CHECK((a.v_m_s - b.v_m_s).norm() < 1e-9);
    CHECK((a.a_m_s2 - b.a_m_s2).norm() < 1e-6);
    CHECK((a.j_m_s3 - b.j_m_s3).norm() < 1e-3);
  }
}

TEST(PassThrough, PassesThroughEveryWaypointInOrder) {
  const std::vector<PlannedPiece> p = plan(kTableTennis);
  std::size_t next = 1;
  for (std::size_t k = 0; k < p.size() && next < kTableTennis.size(); ++k) {
    if ((p[k].poly.end() - kTableTennis[next]).norm() < 1e-12) ++next;
  }
  LONGS_EQUAL(kTableTennis.size(), next);
  LONGS_EQUAL(kTableTennis.size() - 2, p.back().segment);
}

TEST(PassThrough, LimitsHoldAlongTheWholeCurve) {
  const PassThroughLimits lim;
  const std::vector<PlannedPiece> p = plan(kTableTennis, lim);
  double v = 0.0;
  double a = 0.0;
  for (const PlannedPiece& piece : p) {
    double pv = 0.0;
    double pa = 0.0;
    dense_peaks(piece.poly, pv, pa);
    v = std::max(v, pv);
    a = std::max(a, pa);
  }
  CHECK(v <= lim.v_max_m_s);
  CHECK(a <= lim.a_max_m_s2);
  // ... and the plan uses them: within 1 % of both limits.
  CHECK(v > 0.99 * lim.v_max_m_s);
  CHECK(a > 0.99 * lim.a_max_m_s2);
}

TEST(PassThrough, FasterThanRestToRest) {
  double rest = 0.0;
  for (std::size_t k = 1; k < kTableTennis.size(); ++k) {
    const Result<Segment> s = Segment::make(kTableTennis[k - 1], kTableTennis[k], 4.0, 98.1);
    CHECK(s.ok());
    rest += s->duration_s();
  }
  double through = 0.0;
  for (const PlannedPiece& piece : plan(kTableTennis)) through += piece.poly.duration_s();
  DOUBLES_EQUAL(4.509, rest, 0.0005);
  CHECK(through < 0.8 * rest);
}

TEST(PassThrough, AReversalIsPassedAtRest) {
  const std::vector<Vec3> w = {{0.0, 0.0, 0.75}, {0.2, 0.0, 0.75}, {0.0, 0.0, 0.75}};
  const std::vector<PlannedPiece> p = plan(w);
  for (std::size_t k = 1; k < p.size(); ++k) {
    if ((p[k].poly.start() - w[1]).norm() < 1e-12) CHECK(p[k].poly.start_state().v_m_s.norm() < 1e-12);
  }
}

TEST(PassThrough, ADeterministicPlan) {
  const std::vector<PlannedPiece> a = plan(kTableTennis);
  const std::vector<PlannedPiece> b = plan(kTableTennis);
  LONGS_EQUAL(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    CHECK(a[k].poly.duration_s() == b[k].poly.duration_s());
    CHECK(a[k].poly.eval(0.5 * a[k].poly.duration_s()).p_m == b[k].poly.eval(0.5 * b[k].poly.duration_s()).p_m);
  }
}

TEST(PassThrough, BadInputNamesTheSegment) {
  std::vector<PlannedPiece> out(30);
  const std::vector<Vec3> dup = {{0.0, 0.0, 0.75}, {0.2, 0.0, 0.75}, {0.2, 0.0, 0.75}};
  const Result<int> r = plan_pass_through(dup.data(), 3, PassThroughLimits{}, out.data(), 30);
  CHECK(r.status() == Status::kInvalidArgument);
  LONGS_EQUAL(2, r.error().index);
  CHECK(plan_pass_through(dup.data(), 3, PassThroughLimits{}, out.data(), 2).status() == Status::kCapacityExceeded);
  PassThroughLimits neg;
  neg.v_max_m_s = -1.0;
  CHECK(plan_pass_through(kTableTennis.data(), 21, neg, out.data(), 30).status() == Status::kInvalidArgument);
}

// ---- Torque and velocity feasibility ------------------------------------------------------------

#include "dynamics/inverse_dynamics.hpp"
#include "planning/feasibility.hpp"

using robotenis::check_feasibility;
using robotenis::DeltaKinematics;
using robotenis::DynamicsModel;
using robotenis::FeasibilityOptions;
using robotenis::FeasibilityViolation;
using robotenis::InverseDynamics;
using robotenis::Motion;
using robotenis::RobotParams;
using robotenis::SegmentFeasibility;

namespace {

// Peak |tau| per drive over the motion, sampled every 10 us.
Vec3 dense_peak_torque(const Motion& m, const DeltaKinematics& kin, const InverseDynamics& dyn) {
  Vec3 peak = Vec3::Zero();
  for (double t = 0.0; t <= m.duration_s(); t += 1e-5) {
    const CartesianSample c = m.eval(t);
    const Result<robotenis::DynamicsResult> d = dyn.compute(kin, c.p_m, c.v_m_s, c.a_m_s2);
    CHECK(d.ok());
    peak = peak.cwiseMax(d->tau_Nm.cwiseAbs());
  }
  return peak;
}

}  // namespace

TEST_GROUP(Feasibility){};

TEST(Feasibility, PeakTorquesBoundTheDenseOnesClosely) {
  const RobotParams params;
  const DeltaKinematics kin(params);
  const InverseDynamics dyn(params, DynamicsModel::kFull);
  Motion m;
  const Vec3 w[] = {{0.0, 0.0, 0.75}, {-0.2, 0.2, 0.75}, {0.25, 0.1, 0.7}};
  CHECK(m.build(w, 3, 4.0, 98.1).ok());
  SegmentFeasibility seg[2];
  const Result<FeasibilityViolation> r = check_feasibility(m, kin, dyn, FeasibilityOptions{}, seg, 2);
  CHECK(r.ok());
  LONGS_EQUAL(0, r->segment);
  const Vec3 dense = dense_peak_torque(m, kin, dyn);
  for (int k = 0; k < 3; ++k) {
    const double found = std::max(seg[0].peak_torque_Nm[static_cast<std::size_t>(k)],
                                  seg[1].peak_torque_Nm[static_cast<std::size_t>(k)]);
    CHECK(found >= dense[k]);
    CHECK(found <= dense[k] + 0.5);  // the between-samples margin at 1 ms is small
  }
  DOUBLES_EQUAL(m.segment_start_s(1), seg[0].duration_s, 1e-12);
  CHECK(seg[0].peak_speed_m_s <= 4.0 && seg[0].peak_speed_m_s > 3.9);
}

TEST(Feasibility, AMotionThatNeedsMoreThanTheMarginIsRefusedNamingWhereAndWhat) {
  RobotParams params;
  const DeltaKinematics nominal(params);
  const InverseDynamics dyn(params, DynamicsModel::kFull);
  Motion m;
  const Vec3 w[] = {{0.0, 0.0, 0.75}, {-0.2, 0.2, 0.75}};
  CHECK(m.build(w, 2, 2.0, 39.24).ok());
  const Vec3 need = dense_peak_torque(m, nominal, dyn);  // the seed motion: 27.7 / 32.9 / 16.9 N m
  // Drives whose margin (0.9 of the limit) lies between the needs of arms 1 and 2.
  params.drive.torque_limit_Nm = 31.0 / 0.9;
  const DeltaKinematics weak(params);
  SegmentFeasibility seg[1];
  const Result<FeasibilityViolation> r = check_feasibility(m, weak, dyn, FeasibilityOptions{}, seg, 1);
  CHECK(r.ok());
  LONGS_EQUAL(1, r->segment);
  LONGS_EQUAL(2, r->arm);
  CHECK(r->torque);
  DOUBLES_EQUAL(31.0, r->limit, 1e-9);
  CHECK(r->needed > 31.0 && r->needed <= need[1] + 0.5);
  CHECK(r->t_s > 0.0 && r->t_s < m.duration_s());
  CHECK(!seg[0].feasible);
}
