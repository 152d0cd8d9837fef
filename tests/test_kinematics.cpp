// Kinematics checked against independent derivations: the forearm-length
// constraint itself, the tangent half-angle roots of the reference model,
// finite differences of inverse() and forward(), and an SVD of a numerically
// differentiated Jacobian.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include <Eigen/Core>
#include <Eigen/SVD>

#include "core/status.hpp"
#include "kinematics/kinematics.hpp"
#include "params/robot_params.hpp"
#include "support/reference_dynamics.hpp"

#include <CppUTest/TestHarness.h>

using robotenis::Conditioning;
using robotenis::DeltaKinematics;
using robotenis::Error;
using robotenis::JointMotion;
using robotenis::Mat3;
using robotenis::PoseTerms;
using robotenis::Result;
using robotenis::RobotParams;
using robotenis::Status;
using robotenis::Vec3;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

#define CHECK_STATUS(expected, actual) STRCMP_EQUAL(robotenis::to_string(expected), robotenis::to_string(actual))

bool contains(const char* text, const char* part) { return std::strstr(text, part) != nullptr; }

std::string message(const Error& e) {
  char buf[256];
  return std::string(robotenis::format_error(e, "waypoint", buf, sizeof buf));
}

// The workspace grid: 13 x 13 x 7 points including the corners.
template <typename F>
void for_each_grid_point(F f) {
  for (int ix = 0; ix < 13; ++ix) {
    for (int iy = 0; iy < 13; ++iy) {
      for (int iz = 0; iz < 7; ++iz) {
        // lo (1 - t) + hi t lands exactly on the bounds at t = 0 and t = 1.
        const double tx = ix / 12.0;
        const double ty = iy / 12.0;
        const double tz = iz / 6.0;
        f(Vec3(-0.30 * (1.0 - tx) + 0.30 * tx, -0.30 * (1.0 - ty) + 0.30 * ty, 0.60 * (1.0 - tz) + 0.90 * tz));
      }
    }
  }
}

Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v(n(rng), n(rng), n(rng));
  return v.normalized();
}

Vec3 random_point(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> xy(-0.3, 0.3);
  std::uniform_real_distribution<double> z(0.6, 0.9);
  return Vec3(xy(rng), xy(rng), z(rng));
}

// J = dp/dalpha by central differences of forward().
Mat3 numeric_jacobian(const DeltaKinematics& kin, const Vec3& alpha) {
  const double h = 1e-6;
  Mat3 j;
  for (int k = 0; k < 3; ++k) {
    Vec3 dp = Vec3::Zero();
    dp[k] = h;
    const Result<Vec3> plus = kin.forward(alpha + dp);
    const Result<Vec3> minus = kin.forward(alpha - dp);
    CHECK(plus.ok() && minus.ok());
    j.col(k) = (*plus - *minus) / (2.0 * h);
  }
  return j;
}

// Bisects along p0 + s dir for the reach boundary of inverse(); returns the
// last reachable and the first unreachable distance.
void reach_boundary(const DeltaKinematics& kin, const Vec3& p0, const Vec3& dir, double& inside, double& outside) {
  inside = 0.0;
  outside = 4.0;
  CHECK(kin.inverse(p0).ok());
  CHECK(!kin.inverse(p0 + outside * dir).ok());
  for (int n = 0; n < 200 && outside - inside > 1e-13; ++n) {
    const double mid = 0.5 * (inside + outside);
    if (kin.inverse(p0 + mid * dir).ok()) {
      inside = mid;
    } else {
      outside = mid;
    }
  }
}

}  // namespace

TEST_GROUP(Kinematics) {
  RobotParams params;
  DeltaKinematics kin{params};
};

TEST(Kinematics, InverseThenForwardOverTheWholeBox) {
  double worst_fk = 0.0;
  double worst_len = 0.0;
  int points = 0;
  for_each_grid_point([&](const Vec3& p) {
    const Result<Vec3> alpha = kin.inverse(p);
    CHECK_TEXT(alpha.ok(), "inverse() fails inside the workspace box");
    // Independent: each forearm has its length with the reference geometry.
    for (int i = 0; i < 3; ++i) {
      const double len = (reference::platform_joint(params, i, p) - reference::elbow(params, i, (*alpha)[i])).norm();
      worst_len = std::max(worst_len, std::fabs(len - params.geometry.forearm_length_m));
    }
    const Result<Vec3> back = kin.forward(*alpha);
    CHECK_TEXT(back.ok(), "forward() fails on an inverse() result");
    worst_fk = std::max(worst_fk, (*back - p).norm());
    CHECK_TEXT(kin.inverse_checked(p).ok(), "inverse_checked() rejects a point of the box");
    ++points;
  });
  LONGS_EQUAL(13 * 13 * 7, points);
  std::printf("\n  kinematics: max |forward(inverse(p)) - p| = %.3g m, max forearm length error %.3g m\n", worst_fk,
              worst_len);
  CHECK(worst_fk < 1e-9);
  CHECK(worst_len < 1e-12);
}

TEST(Kinematics, ElbowOutBranchIsChosen) {
  double worst = 0.0;
  double min_gap = 1e9;
  for_each_grid_point([&](const Vec3& p) {
    const Result<Vec3> alpha = kin.inverse(p);
    CHECK(alpha.ok());
    for (int i = 0; i < 3; ++i) {
      const reference::ArmRoots r = reference::arm_roots(params, i, p);
      CHECK(r.reachable);
      // Both roots satisfy the constraint (the reference is not vacuous).
      for (double a : {r.alpha_out_rad, r.alpha_in_rad}) {
        const double len = (reference::platform_joint(params, i, p) - reference::elbow(params, i, a)).norm();
        DOUBLES_EQUAL(params.geometry.forearm_length_m, len, 1e-12);
      }
      worst = std::max(worst, std::fabs((*alpha)[i] - r.alpha_out_rad));
      const double la = params.geometry.arm_length_m;
      const double radius_fw = params.geometry.base_radius_m + la * std::cos((*alpha)[i]);
      const double radius_other = params.geometry.base_radius_m + la * std::cos(r.alpha_in_rad);
      min_gap = std::min(min_gap, radius_fw - radius_other);
    }
  });
  std::printf("\n  kinematics: elbow-out root matched to %.3g rad; elbow radius beats the other root by >= %.3f m\n",
              worst, min_gap);
  CHECK(worst < 1e-10);
  CHECK(min_gap > 0.0);
}

TEST(Kinematics, JointVelocityMatchesFiniteDifferencesOfInverse) {
  std::mt19937_64 rng(1);
  const double h = 1e-6;
  double worst = 0.0;
  for (int n = 0; n < 300; ++n) {
    const Vec3 p = random_point(rng);
    const Vec3 dir = random_unit(rng);
    const Result<Vec3> alpha = kin.inverse(p);
    const Result<Vec3> plus = kin.inverse(p + h * dir);
    const Result<Vec3> minus = kin.inverse(p - h * dir);
    CHECK(alpha.ok() && plus.ok() && minus.ok());
    const Vec3 fd = (*plus - *minus) / (2.0 * h);
    const Vec3 w = kin.joint_velocity(kin.pose_terms(p, *alpha), dir);
    worst = std::max(worst, (fd - w).cwiseAbs().maxCoeff());
  }
  std::printf("\n  kinematics: joint_velocity vs central differences (h = 1e-6 m): max error %.3g rad/m\n", worst);
  CHECK(worst < 1e-7);
}

TEST(Kinematics, JointAccelerationMatchesFiniteDifferencesOfVelocity) {
  // Along p(t) = p0 + v t + a t^2 / 2, alpha_ddot(0) = d/dt joint_velocity(p(t), p_dot(t)).
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> mag(0.0, 1.0);
  const double h = 1e-5;
  double worst_rel = 0.0;
  for (int n = 0; n < 300; ++n) {
    const Vec3 p0 = random_point(rng);
    const Vec3 v = 4.0 * mag(rng) * random_unit(rng);
    const Vec3 a = 100.0 * mag(rng) * random_unit(rng);
    auto rate_at = [&](double t) {
      const Vec3 p = p0 + v * t + 0.5 * a * t * t;
      const Result<Vec3> al = kin.inverse(p);
      CHECK(al.ok());
      return Vec3(kin.joint_velocity(kin.pose_terms(p, *al), v + a * t));
    };
    const Vec3 fd = (rate_at(h) - rate_at(-h)) / (2.0 * h);
    const Result<Vec3> al = kin.inverse(p0);
    CHECK(al.ok());
    const PoseTerms t = kin.pose_terms(p0, *al);
    const Vec3 acc = kin.joint_acceleration(t, v, kin.joint_velocity(t, v), a);
    worst_rel = std::max(worst_rel, (fd - acc).cwiseAbs().maxCoeff() / std::max(1.0, acc.cwiseAbs().maxCoeff()));
  }
  std::printf("\n  kinematics: joint_acceleration vs central differences (h = 1e-5 s): max rel. error %.3g\n",
              worst_rel);
  CHECK(worst_rel < 1e-6);
}

TEST(Kinematics, InverseMotionMatchesTheReferenceModel) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> mag(0.0, 1.0);
  double worst = 0.0;
  for (int n = 0; n < 200; ++n) {
    const Vec3 p = random_point(rng);
    const Vec3 v = 4.0 * mag(rng) * random_unit(rng);
    const Vec3 a = 100.0 * mag(rng) * random_unit(rng);
    const Result<JointMotion> m = kin.inverse_motion(p, v, a);
    reference::State s;
    CHECK(m.ok());
    CHECK(reference::solve_state(params, p, v, a, s));
    worst = std::max(worst, (m->alpha_rad - s.alpha_rad).cwiseAbs().maxCoeff());
    worst = std::max(worst, (m->alpha_dot_rad_s - s.alpha_dot_rad_s).cwiseAbs().maxCoeff() / 10.0);
    worst = std::max(worst, (m->alpha_ddot_rad_s2 - s.alpha_ddot_rad_s2).cwiseAbs().maxCoeff() /
                                std::max(1.0, s.alpha_ddot_rad_s2.cwiseAbs().maxCoeff()));
  }
  CHECK(worst < 1e-10);
}

TEST(Kinematics, CartesianVelocityInvertsJointVelocityAndMatchesForward) {
  std::mt19937_64 rng(4);
  const double h = 1e-6;
  double worst_inv = 0.0;
  double worst_fd = 0.0;
  for (int n = 0; n < 300; ++n) {
    const Vec3 p = random_point(rng);
    const Vec3 v = 4.0 * random_unit(rng);
    const Result<Vec3> al = kin.inverse(p);
    CHECK(al.ok());
    const PoseTerms t = kin.pose_terms(p, *al);
    worst_inv = std::max(worst_inv, (kin.cartesian_velocity(t, kin.joint_velocity(t, v)) - v).norm());
    // Platform velocity for an arbitrary joint rate, by differentiating forward().
    const Vec3 w = 5.0 * random_unit(rng);
    const Result<Vec3> plus = kin.forward(*al + h * w);
    const Result<Vec3> minus = kin.forward(*al - h * w);
    CHECK(plus.ok() && minus.ok());
    worst_fd = std::max(worst_fd, ((*plus - *minus) / (2.0 * h) - kin.cartesian_velocity(t, w)).norm());
  }
  std::printf("\n  kinematics: cartesian_velocity round trip %.3g m/s, vs d forward / dt %.3g m/s\n", worst_inv,
              worst_fd);
  CHECK(worst_inv < 1e-12);
  CHECK(worst_fd < 1e-7);
}

TEST(Kinematics, ConditioningOverTheBox) {
  double min_cond = 1.0;
  Vec3 min_at = Vec3::Zero();
  double worst_vs_svd = 0.0;
  for_each_grid_point([&](const Vec3& p) {
    const Result<Vec3> al = kin.inverse(p);
    CHECK(al.ok());
    const Conditioning c = kin.conditioning(kin.pose_terms(p, *al));
    // Independent: singular values of the numerically differentiated forward kinematics.
    const Eigen::JacobiSVD<Mat3> svd(numeric_jacobian(kin, *al));
    const Vec3 sv = svd.singularValues();
    worst_vs_svd = std::max(worst_vs_svd, std::fabs(c.inverse_condition - sv[2] / sv[0]));
    if (c.inverse_condition < min_cond) {
      min_cond = c.inverse_condition;
      min_at = p;
    }
    for (double s : c.arm_sine) CHECK(s > 0.0 && s <= 1.0);
  });
  std::printf("\n  kinematics: min inverse condition over the box %.4f at (%.2f, %.2f, %.2f); vs SVD %.3g\n", min_cond,
              min_at.x(), min_at.y(), min_at.z(), worst_vs_svd);
  CHECK(min_cond >= 0.2);
  CHECK(worst_vs_svd < 1e-6);
}

TEST(Kinematics, NearSingularPoseIsFlagged) {
  // Deep below the base and away from arm 1, arm 1 ends up stretched out
  // straight (arm and forearm in line, d_1 . e_1 = 0): its reach boundary.
  double inside = 0.0;
  double outside = 0.0;
  const Vec3 p0(0.0, 0.0, 0.75);
  const Vec3 dir = Vec3(-0.3, 0.0, 1.0).normalized();
  reach_boundary(kin, p0, dir, inside, outside);
  const Vec3 p = p0 + (inside - 1e-8) * dir;
  const Result<Vec3> al = kin.inverse(p);
  CHECK(al.ok());
  const PoseTerms t = kin.pose_terms(p, *al);
  const Conditioning c = kin.conditioning(t);
  // Arm 1 points at C_1, at full reach L_a + L_b; the other two are not stretched.
  const Vec3 arm_dir =
      reference::elbow(params, 0, (*al)[0]) - params.geometry.base_radius_m * reference::radial(params, 0);
  CHECK(arm_dir.normalized().dot(t.d[0].normalized()) > 1.0 - 1e-6);
  DOUBLES_EQUAL(
      params.geometry.arm_length_m + params.geometry.forearm_length_m,
      (reference::platform_joint(params, 0, p) - params.geometry.base_radius_m * reference::radial(params, 0)).norm(),
      1e-7);
  CHECK(reference::arm_roots(params, 0, p).discriminant < 1e-7);
  CHECK(c.arm_sine[0] < 1e-3);
  CHECK(c.arm_sine[1] > 0.2 && c.arm_sine[2] > 0.2);
  // Independent: the numerically differentiated forward kinematics is nearly rank-deficient too.
  const Eigen::JacobiSVD<Mat3> svd(numeric_jacobian(kin, *al));
  const double svd_cond = svd.singularValues()[2] / svd.singularValues()[0];
  std::printf("\n  kinematics: arm 1 stretched at p = (%.4f, %.4f, %.4f) m: inverse condition %.3g (SVD %.3g)\n", p.x(),
              p.y(), p.z(), c.inverse_condition, svd_cond);
  CHECK(c.inverse_condition < DeltaKinematics::kMinInverseCondition);
  CHECK(svd_cond < DeltaKinematics::kMinInverseCondition);
  const Error e = kin.check_conditioning(t);
  CHECK_STATUS(Status::kNearSingular, e.code);
  // The stretched arm is named first (its own alignment check), before the whole-pose ratio.
  LONGS_EQUAL(1, e.arm);
  DOUBLES_EQUAL(DeltaKinematics::kMinArmSine, e.limit, 0.0);
  CHECK(e.value < e.limit);
  CHECK_TEXT(contains(message(e).c_str(), "arm 1: arm and forearm nearly aligned"), message(e).c_str());

  // inverse_checked() reports it once the box and the joint limits admit the point
  // (arm 1 is past 90 degrees there).
  RobotParams wide = params;
  wide.limits.workspace_max_m[2] = 2.0;
  wide.limits.workspace_min_m[0] = -2.0;
  wide.limits.joint_max_rad = 150.0 * robotenis::kDegToRad;
  const DeltaKinematics kin_wide(wide);
  CHECK_STATUS(Status::kNearSingular, kin_wide.inverse_checked(p).status());
  // With the reference limits the same point is outside the workspace first.
  CHECK_STATUS(Status::kOutsideWorkspace, kin.inverse_checked(p).status());
  // 5 cm back along the ray the pose is usable again.
  const Vec3 q = p0 + (inside - 0.05) * dir;
  CHECK(kin_wide.inverse_checked(q).ok());
}

TEST(Kinematics, AllArmsStretchedTogetherIsFlagged) {
  // On the z axis, far below the base, all three arms stretch out at once: J
  // shrinks evenly, so sigma_min / sigma_max alone stays well above its limit.
  // The per-arm alignment check must still flag the pose.
  double inside = 0.0;
  double outside = 0.0;
  const Vec3 p0(0.0, 0.0, 0.75);
  const Vec3 dir(0.0, 0.0, 1.0);
  reach_boundary(kin, p0, dir, inside, outside);
  const Vec3 p = p0 + (inside - 1e-9) * dir;
  const Result<Vec3> al = kin.inverse(p);
  CHECK(al.ok());
  const PoseTerms t = kin.pose_terms(p, *al);
  const Conditioning c = kin.conditioning(t);
  for (int i = 0; i < 3; ++i) CHECK(c.arm_sine[static_cast<std::size_t>(i)] < 1e-3);
  CHECK(c.inverse_condition > DeltaKinematics::kMinInverseCondition);
  const Error e = kin.check_conditioning(t);
  CHECK_STATUS(Status::kNearSingular, e.code);
  LONGS_EQUAL(1, e.arm);
  CHECK_TEXT(contains(message(e).c_str(), "arm 1"), message(e).c_str());
  // 10 cm back up the axis every arm is well bent and the pose passes.
  const Vec3 q = p0 + (inside - 0.10) * dir;
  CHECK_STATUS(Status::kOk, kin.check_conditioning(kin.pose_terms(q, *kin.inverse(q))).status());
}

TEST(Kinematics, TheConditioningBoundIsBelowTheEigenvaluesAndTheVerdictTheirs) {
  // check_conditioning skips the eigenvalues when inverse_condition_bound
  // shows the pose well conditioned. The bound must never be above the
  // figure conditioning() gives (itself checked against an SVD above), on
  // poses of the robot and on arbitrary forearm vectors from well conditioned
  // to nearly singular; and the verdict must be the one of that figure.
  // J = A^-1 D with A = I and D = diag(s, 1, 1): singular values s, 1, 1, and
  // the bound sqrt(4 s^2 / (s^2 + 2)^3) exactly.
  for (const double s : {1.0, 0.5, 0.2, 0.05, 0.01}) {
    PoseTerms t{};
    for (std::size_t i = 0; i < 3; ++i) {
      t.d[i] = Vec3::Unit(static_cast<Eigen::Index>(i));
      t.e[i] = Vec3::Unit(static_cast<Eigen::Index>(i));
      t.d_dot_e[i] = i == 0 ? s : 1.0;
    }
    DOUBLES_EQUAL(s, kin.conditioning(t).inverse_condition, 1e-12);
    DOUBLES_EQUAL(std::sqrt(4.0 * s * s / std::pow(s * s + 2.0, 3)), kin.inverse_condition_bound(t), 1e-12);
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> squash(0.0, 1.0);
  int below = 0;     // inverse condition under the minimum (arm sines fine)
  int fallback = 0;  // the bound could not show it, the eigenvalues did
  int skipped = 0;   // the bound showed it
  double worst_ratio = 0.0;
  for (int trial = 0; trial < 20000; ++trial) {
    PoseTerms t{};
    // Forearm vectors squashed toward a plane or a line now and then: nearly singular.
    const double flat = std::pow(squash(rng), 3);
    for (std::size_t i = 0; i < 3; ++i) {
      t.d[i] = Vec3(u(rng), u(rng), flat * u(rng)) * 0.4;
      // e_i with d_i . e_i large enough for the arm sines to pass: the ratio decides.
      t.e[i] = (t.d[i].normalized() + 0.5 * Vec3(u(rng), u(rng), u(rng))) * 0.3;
      t.d_dot_e[i] = t.d[i].dot(t.e[i]);
    }
    const Conditioning c = kin.conditioning(t);
    const double bound = kin.inverse_condition_bound(t);
    // (Below 1e-6 the eigenvalues' own rounding is the larger: conditioning() may say 0.)
    if (c.inverse_condition > 1e-6) CHECK(bound <= c.inverse_condition * (1.0 + 1e-9));
    if (bound >= DeltaKinematics::kMinInverseCondition)
      CHECK(c.inverse_condition >= DeltaKinematics::kMinInverseCondition);
    if (c.inverse_condition > 1e-6) worst_ratio = std::max(worst_ratio, bound / c.inverse_condition);
    // The verdict of conditioning()'s figures, as check_conditioning gave it before the bound.
    Error expected{};
    for (int i = 0; i < 3 && expected.code == Status::kOk; ++i) {
      if (c.arm_sine[static_cast<std::size_t>(i)] < DeltaKinematics::kMinArmSine) {
        expected = Error{Status::kNearSingular, static_cast<std::int16_t>(i + 1), "",
                         c.arm_sine[static_cast<std::size_t>(i)], DeltaKinematics::kMinArmSine};
      }
    }
    if (expected.code == Status::kOk && c.inverse_condition < DeltaKinematics::kMinInverseCondition) {
      expected = Error{Status::kNearSingular, 0, "", c.inverse_condition, DeltaKinematics::kMinInverseCondition};
      ++below;
    } else if (expected.code == Status::kOk) {
      (bound >= DeltaKinematics::kMinInverseCondition ? skipped : fallback) += 1;
    }
    const Error e = kin.check_conditioning(t);
    CHECK_STATUS(expected.code, e.code);
    LONGS_EQUAL(expected.arm, e.arm);
    CHECK(expected.value == e.value);
  }
  std::printf(
      "\n  conditioning bound: %d poses below the minimum, %d shown by the bound, %d by the eigenvalues; "
      "bound / figure at most %.3f\n",
      below, skipped, fallback, worst_ratio);
  CHECK(below >= 100);
  CHECK(skipped >= 1000);
  CHECK(fallback >= 100);
  // The robot's own poses over the box: the bound shows every one (the figure is above 0.2 there).
  for_each_grid_point([&](const Vec3& p) {
    const PoseTerms t = kin.pose_terms(p, *kin.inverse(p));
    const double bound = kin.inverse_condition_bound(t);
    CHECK(bound <= kin.conditioning(t).inverse_condition * (1.0 + 1e-9));
    CHECK(bound >= DeltaKinematics::kMinInverseCondition);
  });
}

TEST(Kinematics, UnreachablePointNamesItsArm) {
  // Moving away from arm k stretches arm k alone past its reach.
  for (int k = 0; k < 3; ++k) {
    const Vec3 p0(0.0, 0.0, 0.75);
    const Vec3 dir = -reference::radial(params, k);
    double inside = 0.0;
    double outside = 0.0;
    reach_boundary(kin, p0, dir, inside, outside);
    const Vec3 p = p0 + (outside + 1e-6) * dir;
    for (int i = 0; i < 3; ++i) {
      const reference::ArmRoots r = reference::arm_roots(params, i, p);
      CHECK_TEXT(r.reachable == (i != k), "the construction should leave exactly one arm short");
    }
    const Result<Vec3> al = kin.inverse(p);
    CHECK_STATUS(Status::kUnreachable, al.status());
    LONGS_EQUAL(k + 1, al.error().arm);
    const std::string text = message(al.error());
    const std::string arm_text = "arm " + std::to_string(k + 1);
    CHECK_TEXT(contains(text.c_str(), arm_text.c_str()), text.c_str());
    CHECK_TEXT(contains(text.c_str(), "unreachable"), text.c_str());
    CHECK_TEXT(contains(text.c_str(), "reach"), text.c_str());
  }
  // A point the forearms cannot reach at all, e.g. far below.
  const Result<Vec3> far = kin.inverse(Vec3(0.0, 0.0, 3.0));
  CHECK_STATUS(Status::kUnreachable, far.status());
  // inverse_checked(): the workspace check comes first for such points.
  CHECK_STATUS(Status::kOutsideWorkspace, kin.inverse_checked(Vec3(0.0, 0.0, 3.0)).status());
}

TEST(Kinematics, OutsideWorkspaceNamesAxisAndBound) {
  struct Case {
    Vec3 p;
    const char* what;
    double limit;
  };
  const Case cases[] = {
      {Vec3(-0.301, 0.0, 0.75), "x below the workspace minimum", -0.30},
      {Vec3(0.301, 0.0, 0.75), "x above the workspace maximum", 0.30},
      {Vec3(0.0, -0.301, 0.75), "y below the workspace minimum", -0.30},
      {Vec3(0.0, 0.301, 0.75), "y above the workspace maximum", 0.30},
      {Vec3(0.0, 0.0, 0.599), "z below the workspace minimum", 0.60},
      {Vec3(0.0, 0.0, 0.901), "z above the workspace maximum", 0.90},
  };
  for (const Case& c : cases) {
    const Result<Vec3> r = kin.inverse_checked(c.p);
    CHECK_STATUS(Status::kOutsideWorkspace, r.status());
    LONGS_EQUAL(0, r.error().arm);
    DOUBLES_EQUAL(c.limit, r.error().limit, 1e-15);
    const std::string text = message(r.error());
    CHECK_TEXT(contains(text.c_str(), c.what), text.c_str());
    CHECK_TEXT(contains(text.c_str(), "outside workspace"), text.c_str());
    const Error direct = kin.check_workspace(c.p);
    CHECK_STATUS(Status::kOutsideWorkspace, direct.code);
  }
  // The bounds themselves belong to the box.
  CHECK(kin.inverse_checked(Vec3(0.30, -0.30, 0.90)).ok());
  CHECK(kin.inverse_checked(Vec3(-0.30, 0.30, 0.60)).ok());
}

TEST(Kinematics, JointLimitNamesArmAndLimit) {
  // A point whose three angles differ; narrow limits placed between them.
  const Vec3 p(0.12, -0.07, 0.82);
  reference::State s;
  CHECK(reference::solve_state(params, p, Vec3::Zero(), Vec3::Zero(), s));
  int hi = 0;
  int lo = 0;
  for (int i = 1; i < 3; ++i) {
    if (s.alpha_rad[i] > s.alpha_rad[hi]) hi = i;
    if (s.alpha_rad[i] < s.alpha_rad[lo]) lo = i;
  }
  const int mid = 3 - hi - lo;
  CHECK(hi != lo);
  {
    RobotParams narrow = params;
    narrow.limits.joint_max_rad = 0.5 * (s.alpha_rad[hi] + s.alpha_rad[mid]);
    const Result<Vec3> r = DeltaKinematics(narrow).inverse_checked(p);
    CHECK_STATUS(Status::kJointLimit, r.status());
    LONGS_EQUAL(hi + 1, r.error().arm);
    DOUBLES_EQUAL(s.alpha_rad[hi], r.error().value, 1e-10);
    DOUBLES_EQUAL(narrow.limits.joint_max_rad, r.error().limit, 0.0);
    const std::string text = message(r.error());
    const std::string arm_text = "arm " + std::to_string(hi + 1);
    CHECK_TEXT(contains(text.c_str(), arm_text.c_str()), text.c_str());
    CHECK_TEXT(contains(text.c_str(), "maximum"), text.c_str());
    CHECK_TEXT(contains(text.c_str(), "joint limit"), text.c_str());
  }
  {
    RobotParams narrow = params;
    narrow.limits.joint_min_rad = 0.5 * (s.alpha_rad[lo] + s.alpha_rad[mid]);
    const Result<Vec3> r = DeltaKinematics(narrow).inverse_checked(p);
    CHECK_STATUS(Status::kJointLimit, r.status());
    LONGS_EQUAL(lo + 1, r.error().arm);
    const std::string text = message(r.error());
    const std::string arm_text = "arm " + std::to_string(lo + 1);
    CHECK_TEXT(contains(text.c_str(), arm_text.c_str()), text.c_str());
    CHECK_TEXT(contains(text.c_str(), "minimum"), text.c_str());
  }
  // check_joint_limits() with the reference limits [-35 deg, 88 deg].
  const Error above = kin.check_joint_limits(Vec3(0.1, 89.0 * robotenis::kDegToRad, 0.1));
  CHECK_STATUS(Status::kJointLimit, above.code);
  LONGS_EQUAL(2, above.arm);
  CHECK(contains(above.what, "above the joint maximum"));
  const Error below = kin.check_joint_limits(Vec3(0.1, 0.1, -36.0 * robotenis::kDegToRad));
  CHECK_STATUS(Status::kJointLimit, below.code);
  LONGS_EQUAL(3, below.arm);
  CHECK(contains(below.what, "below the joint minimum"));
  CHECK_STATUS(Status::kOk, kin.check_joint_limits(Vec3(-34.9, 87.9, 0.0) * robotenis::kDegToRad).status());
}

TEST(Kinematics, NonFiniteInputIsRejected) {
  for (double bad : {kNaN, kInf, -kInf}) {
    for (int k = 0; k < 3; ++k) {
      Vec3 p(0.0, 0.0, 0.75);
      p[k] = bad;
      CHECK_STATUS(Status::kInvalidArgument, kin.inverse(p).status());
      CHECK_STATUS(Status::kInvalidArgument, kin.inverse_checked(p).status());
      Vec3 a(0.3, 0.3, 0.3);
      a[k] = bad;
      CHECK_STATUS(Status::kInvalidArgument, kin.forward(a).status());
      Vec3 v = Vec3::Zero();
      v[k] = bad;
      CHECK_STATUS(Status::kInvalidArgument, kin.inverse_motion(Vec3(0.0, 0.0, 0.75), v, Vec3::Zero()).status());
      CHECK_STATUS(Status::kInvalidArgument, kin.inverse_motion(Vec3(0.0, 0.0, 0.75), Vec3::Zero(), v).status());
      CHECK_STATUS(Status::kInvalidArgument, kin.inverse_motion(p, Vec3::Zero(), Vec3::Zero()).status());
    }
  }
  const std::string text = message(kin.inverse(Vec3(kNaN, 0.0, 0.75)).error());
  CHECK_TEXT(contains(text.c_str(), "not finite"), text.c_str());
}

TEST(Kinematics, ForwardReportsSpheresThatDoNotMeet) {
  // Forearms shorter than the circumradius of the elbows cannot meet.
  RobotParams shortp = params;
  shortp.geometry.forearm_length_m = 0.3;
  const DeltaKinematics k(shortp);
  CHECK_STATUS(Status::kUnreachable, k.forward(Vec3::Zero()).status());
  // Identical elbows (all azimuths equal): no unique intersection.
  RobotParams same = params;
  same.geometry.arm_azimuth_rad = {0.0, 0.0, 0.0};
  CHECK_STATUS(Status::kNearSingular, DeltaKinematics(same).forward(Vec3(0.3, 0.3, 0.3)).status());
}
