// The pass-through plan as the controller flies it (PassThroughMotion, a
// MotionPath): continuity where its pieces join, rest at its ends, the
// lookups against a linear scan, path validation (a Motion gets the same
// verdict as validate_motion; a curve that bulges out of the box is caught
// between the waypoints), and the paper's motion flown on the simulated robot.
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "config/motion_file.hpp"
#include "host_sim/simulation.hpp"
#include "planning/pass_through_motion.hpp"
#include "trajectory/trajectory.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;

namespace {

constexpr int kCapacity = pass_through_pieces_for(Motion::kMaxWaypoints);
// Built before main(): the storage is a program's static array, as on the board.
std::array<PlannedPiece, kCapacity> g_storage;

std::vector<Vec3> paper_waypoints() {
  const Result<std::vector<Vec3>> w = config::load_waypoints(ROBOTENIS_SOURCE_DIR "/tools/data/motion-paper.csv");
  CHECK_TEXT(w.ok(), w.ok() ? "" : w.error().what);
  return *w;
}

struct Paper {
  PassThroughMotion motion{g_storage.data(), kCapacity};
  Paper() {
    const std::vector<Vec3> w = paper_waypoints();
    const Result<void> r = motion.plan(w.data(), static_cast<int>(w.size()), PassThroughLimits{});
    CHECK_TEXT(r.ok(), r.ok() ? "" : r.error().what);
  }
};

}  // namespace

TEST_GROUP(PassThroughMotion){};

TEST(PassThroughMotion, PiecesJoinContinuouslyAndTheEndsAreAtRest) {
  Paper p;
  const PassThroughMotion& m = p.motion;
  const std::vector<Vec3> w = paper_waypoints();
  LONGS_EQUAL(static_cast<long>(w.size()) - 1, m.segment_count());
  CHECK(m.piece_count() >= m.segment_count());
  CHECK(m.piece_count() <= kPiecesPerSegment * m.segment_count());
  CHECK((m.start_point() - w.front()).norm() < 1e-12);
  CHECK((m.end_point() - w.back()).norm() < 1e-12);
  const CartesianSample first = m.eval(-1.0, -1);
  const CartesianSample last = m.eval(m.duration_s() + 1.0, -1);
  CHECK(first.v_m_s.norm() < 1e-12 && first.a_m_s2.norm() < 1e-9);
  CHECK(last.v_m_s.norm() < 1e-12 && last.a_m_s2.norm() < 1e-9);
  for (int i = 1; i < m.piece_count(); ++i) {
    // Each side of the join from its own piece: the states agree to rounding.
    const CartesianSample a = m.piece(i - 1).poly.eval(m.piece(i - 1).poly.duration_s());
    const CartesianSample b = m.piece(i).poly.eval(0.0);
    CHECK(std::fabs(m.piece_start_s(i) - (m.piece_start_s(i - 1) + m.piece(i - 1).poly.duration_s())) < 1e-12);
    CHECK((a.p_m - b.p_m).norm() < 1e-9);
    CHECK((a.v_m_s - b.v_m_s).norm() < 1e-7);
    CHECK((a.a_m_s2 - b.a_m_s2).norm() < 1e-4);
    CHECK(m.segment_of_piece(i) >= m.segment_of_piece(i - 1));
    CHECK(m.segment_of_piece(i) <= m.segment_of_piece(i - 1) + 1);
  }
  // Each segment ends at its waypoint.
  for (int s = 1; s < m.segment_count(); ++s) {
    const double t = m.segment_start_s(s);
    CHECK((m.eval(t, -1).p_m - w[static_cast<std::size_t>(s)]).norm() < 1e-9);
  }
}

TEST(PassThroughMotion, LookupsAgreeWithALinearScan) {
  Paper p;
  const PassThroughMotion& m = p.motion;
  int hint = 0;
  for (double t = -0.01; t < m.duration_s() + 0.01; t += 0.00037) {
    int scan = 0;
    for (int i = 0; i < m.piece_count(); ++i)
      if (m.piece_start_s(i) <= t) scan = i;
    hint = m.piece_at(t, hint);
    LONGS_EQUAL(scan, hint);
    LONGS_EQUAL(scan, m.piece_at(t, -1));
    LONGS_EQUAL(m.segment_of_piece(scan), m.segment_at(t, hint));
  }
}

TEST(PassThroughMotion, PlanErrorsLeaveItEmpty) {
  PassThroughMotion m(g_storage.data(), 2);  // too small for three segments
  const std::array<Vec3, 4> w{Vec3(0, 0, 0.75), Vec3(0.1, 0, 0.75), Vec3(0.1, 0.1, 0.75), Vec3(0, 0.1, 0.7)};
  const Result<void> r = m.plan(w.data(), 4, PassThroughLimits{});
  CHECK_FALSE(r.ok());
  LONGS_EQUAL(static_cast<int>(Status::kCapacityExceeded), static_cast<int>(r.error().code));
  LONGS_EQUAL(0, m.piece_count());
  CHECK_FALSE(validate_path(m, DeltaKinematics(RobotParams{})).ok());
}

TEST_GROUP(ValidatePath){};

TEST(ValidatePath, AMotionGetsTheVerdictOfValidateMotion) {
  const DeltaKinematics kin{RobotParams{}};
  const std::array<Vec3, 3> inside{Vec3(0, 0, 0.75), Vec3(0.2, -0.1, 0.7), Vec3(-0.1, 0.2, 0.85)};
  auto m = std::make_unique<Motion>();
  CHECK(m->build(inside.data(), 3, 4.0, 98.1).ok());
  CHECK(validate_motion(*m, kin).ok());
  CHECK(validate_path(*m, kin).ok());
  const std::array<Vec3, 3> outside{Vec3(0, 0, 0.75), Vec3(0.2, -0.1, 0.7), Vec3(-0.1, 0.35, 0.85)};
  CHECK(m->build(outside.data(), 3, 4.0, 98.1).ok());
  const Result<void> a = validate_motion(*m, kin);
  const Result<void> b = validate_path(*m, kin);
  CHECK_FALSE(a.ok());
  CHECK_FALSE(b.ok());
  LONGS_EQUAL(static_cast<int>(a.error().code), static_cast<int>(b.error().code));
  LONGS_EQUAL(2, b.error().index);
}

TEST(ValidatePath, ACurveThatBulgesOutOfTheBoxIsCaughtBetweenWaypoints) {
  // A right-angle turn at (0.1, 0, 0.75): through it at speed along the bisector, the curve overshoots in x.
  const std::array<Vec3, 3> w{Vec3(-0.2, 0, 0.75), Vec3(0.1, 0, 0.75), Vec3(0.1, 0.25, 0.75)};
  PassThroughMotion m(g_storage.data(), kCapacity);
  CHECK(m.plan(w.data(), 3, PassThroughLimits{}).ok());
  double x_max = -1.0;
  for (double t = 0.0; t <= m.duration_s(); t += 1e-5) x_max = std::fmax(x_max, m.eval(t, -1).p_m.x());
  std::printf("\n  right-angle turn: the curve reaches x = %.4f m past the waypoint's 0.1000 m", x_max);
  CHECK(x_max > 0.1 + 1e-3);  // the test needs a bulge of at least a millimetre
  RobotParams tight;
  tight.limits.workspace_max_m[0] = 0.5 * (0.1 + x_max);  // every waypoint inside, the curve not
  const Result<void> r = validate_path(m, DeltaKinematics(tight));
  CHECK_FALSE(r.ok());
  LONGS_EQUAL(static_cast<int>(Status::kOutsideWorkspace), static_cast<int>(r.error().code));
  tight.limits.workspace_max_m[0] = x_max + 1e-4;  // just above the dense maximum: accepted
  MotionCheckOptions kinematic_only;
  kinematic_only.torque_margin = 0.0;  // this turn at 10 g needs more torque than the drives give (see below)
  const Result<void> ok = validate_path(m, DeltaKinematics(tight), kinematic_only);
  CHECK_TEXT(ok.ok(), ok.ok() ? "" : ok.error().what);
}

TEST_GROUP(PaperMotion){};

TEST(PaperMotion, FlownWithPassThroughOnTheSimulatedRobot) {
  Paper p;
  const DeltaKinematics kin{RobotParams{}};
  const Result<void> valid = validate_path(p.motion, kin);
  CHECK_TEXT(valid.ok(), valid.ok() ? "" : valid.error().what);
  for (const double scale : {1.0, 1.2, 0.8}) {
    host_sim::SimOptions o;
    o.plant.mass_scale = scale;
    o.record_log = false;
    host_sim::SimSummary s;
    const Result<void> r = host_sim::run_simulation(RobotParams{}, p.motion, o, s, nullptr);
    CHECK_TEXT(r.ok(), r.ok() ? "" : r.error().what);
    std::printf(
        "\n  paper motion x%.1f: %.3f s, peak %.3f m/s %.2f g, error max %.3f rms %.3f mm, torque %.1f %.1f %.1f N m,"
        " saturated %llu %llu %llu, clamped %llu %llu %llu",
        scale, p.motion.duration_s(), s.peak_speed_mps, s.peak_accel_g, s.max_position_error_mm,
        s.rms_position_error_mm, s.peak_torque_Nm[0], s.peak_torque_Nm[1], s.peak_torque_Nm[2],
        static_cast<unsigned long long>(s.saturated_ticks[0]), static_cast<unsigned long long>(s.saturated_ticks[1]),
        static_cast<unsigned long long>(s.saturated_ticks[2]), static_cast<unsigned long long>(s.clamped_ticks[0]),
        static_cast<unsigned long long>(s.clamped_ticks[1]), static_cast<unsigned long long>(s.clamped_ticks[2]));
    CHECK(s.completed);
    // Measured: 0.007 mm nominal, 1.31 / 1.20 mm at x1.2 / x0.8 (the goals: 0.5 and 2.5 mm).
    CHECK(s.max_position_error_mm < (scale == 1.0 ? 0.02 : 1.5));
    if (scale != 1.0) continue;
    // The paper's figures (<= 3.2 s, >= 3.9 m/s, >= 9.5 g), measured on the plant, within 4 m/s
    // and 10 g, and no drive at its torque or velocity limit (measured: 3.088 s, 3.964 m/s, 9.75 g,
    // 126 N m at most).
    CHECK(p.motion.duration_s() <= 3.2);
    CHECK(s.peak_speed_mps >= 3.9 && s.peak_speed_mps <= 4.0);
    CHECK(s.peak_accel_g >= 9.5 && s.peak_accel_g <= 10.0);
    for (std::size_t i = 0; i < 3; ++i) {
      LONGS_EQUAL(0, s.saturated_ticks[i]);
      LONGS_EQUAL(0, s.clamped_ticks[i]);
      CHECK(s.peak_torque_Nm[i] < 0.9 * RobotParams{}.drive.torque_limit_Nm);
    }
  }
}
