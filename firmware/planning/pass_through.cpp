#include "planning/pass_through.hpp"

#include <cmath>

namespace robotenis {
namespace {

constexpr double kMinLength_m = 1e-6;
constexpr double kParallelEps = 1e-9;  // |d_in + d_out| below this: a reversal, the via is a stop
constexpr double kScanGrowth = 1.3;    // transition length scan: each step 30 % longer
constexpr int kScanSteps = 40;         // from the lower bound: up to 3.6e4 times it
constexpr double kScanStart_m = 1e-3;
constexpr int kBisections = 12;              // then ~1e-4 relative
constexpr double kMinCruiseFraction = 0.02;  // the slowest cruise tried, as a share of the speed limit
constexpr int kCruiseBisections = 7;         // cruise speed to ~0.8 % of the limit
constexpr double kViaBackoff = 0.9;          // via speed reduction when a segment has no plan
constexpr int kViaBackoffSteps = 60;         // 0.9^60 ~ 0.2 %
constexpr double kImproveStep = 0.1;         // relative change of a via speed in the local search
constexpr double kInfeasible_s = 1e9;

struct Via {
  Vec3 p = Vec3::Zero();
  Vec3 dir = Vec3::Zero();  // unit velocity direction (zero at a rest)
  double speed = 0.0;
};

BoundaryState at_via(const Via& v) {
  BoundaryState s;
  s.p_m = v.p;
  s.v_m_s = v.dir * v.speed;
  return s;
}

BoundaryState on_line(const Vec3& p, const Vec3& dir, double speed) {
  BoundaryState s;
  s.p_m = p;
  s.v_m_s = dir * speed;
  return s;
}

bool within(const PolySegment& s, const PassThroughLimits& lim) {
  return s.within_limits(lim.check_spacing_s, lim.v_max_m_s, lim.a_max_m_s2);
}

/// A transition between a via and a point at distance `length` along the line
/// `dir` from it, at speed `cruise` there; `outgoing` says which end is the via.
/// Its duration is that of a linear speed change over the length.
Result<PolySegment> transition(const Via& via, const Vec3& dir, double cruise, double length, bool outgoing) {
  const double T = 2.0 * length / (via.speed + cruise);
  if (outgoing) return PolySegment::make(at_via(via), on_line(via.p + dir * length, dir, cruise), T);
  return PolySegment::make(on_line(via.p - dir * length, dir, cruise), at_via(via), T);
}

/// The shortest transition length within the limits, or a negative number if none.
double shortest_transition(const Via& via, const Vec3& dir, double cruise, bool outgoing, double max_length,
                           const PassThroughLimits& lim) {
  auto ok = [&](double len) {
    const Result<PolySegment> s = transition(via, dir, cruise, len, outgoing);
    return s.ok() && within(*s, lim);
  };
  // No shorter than the speed change at the acceleration limit, along a straight line.
  const double dv2 = std::fabs(cruise * cruise - via.speed * via.speed);
  double lo = 0.0;
  double hi = std::fmax(kScanStart_m, dv2 / (2.0 * lim.a_max_m_s2));
  if (hi > max_length) return -1.0;
  // A transition longer than the segment cannot fit: the scan stops there.
  int step = 0;
  for (; step < kScanSteps && !ok(hi); ++step) {
    lo = hi;
    if (hi >= max_length) return -1.0;
    hi = std::fmin(hi * kScanGrowth, max_length);
  }
  if (step == kScanSteps) return -1.0;
  for (int b = 0; b < kBisections; ++b) {
    const double mid = 0.5 * (lo + hi);
    (ok(mid) ? hi : lo) = mid;
  }
  return hi;
}

/// How segment a -> b is flown: the cruise speed and the two transition lengths.
struct SegmentPlan {
  double cruise = 0.0;
  double out_len = 0.0;  // transition out of a
  double in_len = 0.0;   // transition into b
  double time_s = kInfeasible_s;
};

SegmentPlan try_cruise(const Via& a, const Via& b, double cruise, const PassThroughLimits& lim) {
  SegmentPlan plan;
  const Vec3 delta = b.p - a.p;
  const double length = delta.norm();
  const Vec3 dir = delta / length;
  const double out_len = shortest_transition(a, dir, cruise, true, length, lim);
  if (out_len < 0.0) return plan;
  const double in_len = shortest_transition(b, dir, cruise, false, length - out_len, lim);
  if (in_len < 0.0) return plan;
  plan.cruise = cruise;
  plan.out_len = out_len;
  plan.in_len = in_len;
  plan.time_s =
      2.0 * out_len / (a.speed + cruise) + 2.0 * in_len / (b.speed + cruise) + (length - out_len - in_len) / cruise;
  return plan;
}

/// The fastest cruise speed between the via speeds and the limit for which
/// the transitions fit the segment (bisection), or an infeasible plan.
SegmentPlan plan_segment(const Via& a, const Via& b, const PassThroughLimits& lim) {
  SegmentPlan best = try_cruise(a, b, lim.v_max_m_s, lim);
  if (best.time_s < kInfeasible_s) return best;
  double lo = std::fmax(std::fmax(a.speed, b.speed), kMinCruiseFraction * lim.v_max_m_s);
  best = try_cruise(a, b, lo, lim);
  if (best.time_s >= kInfeasible_s) return best;
  double hi = lim.v_max_m_s;
  for (int k = 0; k < kCruiseBisections; ++k) {
    const double mid = 0.5 * (lo + hi);
    const SegmentPlan p = try_cruise(a, b, mid, lim);
    if (p.time_s < kInfeasible_s) {
      best = p;
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return best;
}

Result<void> check_input(const Vec3* wp, int count, const PassThroughLimits& lim, int out_capacity) {
  if (!std::isfinite(lim.v_max_m_s) || !(lim.v_max_m_s > 0.0)) {
    return Error{Status::kInvalidArgument, 0, "v_max must be a positive number [m/s]", lim.v_max_m_s, 0.0};
  }
  if (!std::isfinite(lim.a_max_m_s2) || !(lim.a_max_m_s2 > 0.0)) {
    return Error{Status::kInvalidArgument, 0, "a_max must be a positive number [m/s^2]", lim.a_max_m_s2, 0.0};
  }
  if (!std::isfinite(lim.check_spacing_s) || !(lim.check_spacing_s > 0.0)) {
    return Error{Status::kInvalidArgument, 0, "check spacing must be > 0 [s]", lim.check_spacing_s, 0.0};
  }
  if (wp == nullptr || count < 2) {
    return Error{Status::kInvalidArgument, 0, "a motion needs at least 2 waypoints", static_cast<double>(count), 2.0};
  }
  if (count > kMaxPassThroughWaypoints) {
    return Error{Status::kCapacityExceeded, 0, "too many waypoints", static_cast<double>(count),
                 kMaxPassThroughWaypoints};
  }
  if ((count - 1) * kPiecesPerSegment > out_capacity) {
    return Error{Status::kCapacityExceeded, 0, "too many segments for the plan's capacity",
                 static_cast<double>(count - 1), static_cast<double>(out_capacity) / kPiecesPerSegment};
  }
  for (int k = 0; k + 1 < count; ++k) {
    const double len = (wp[k + 1] - wp[k]).norm();
    if (!std::isfinite(len)) return Error{Status::kInvalidArgument, 0, "waypoint is not finite", 0.0, 0.0, k + 1};
    if (!(len > kMinLength_m)) return Error{Status::kInvalidArgument, 0, "segment has zero length", len, 0.0, k + 1};
  }
  return {};
}

/// Directions and first-guess speeds at the vias: a straight pass at the speed
/// limit, a turn slower (cos^2 of half the turning angle), a reversal a stop.
void init_vias(const Vec3* wp, int count, const PassThroughLimits& lim, Via* via) {
  for (int i = 0; i < count; ++i) {
    via[i] = Via{};
    via[i].p = wp[i];
    if (i == 0 || i == count - 1) continue;
    const Vec3 b = (wp[i] - wp[i - 1]).normalized() + (wp[i + 1] - wp[i]).normalized();
    if (b.norm() < kParallelEps) continue;
    via[i].dir = b.normalized();
    const double cos_half = 0.5 * b.norm();
    via[i].speed = lim.v_max_m_s * cos_half * cos_half;
  }
}

double time_around(const Via* via, int i, const PassThroughLimits& lim) {
  return plan_segment(via[i - 1], via[i], lim).time_s + plan_segment(via[i], via[i + 1], lim).time_s;
}

/// Lowers via speeds until every segment has a plan; then a local search on the total time.
void choose_via_speeds(int count, const PassThroughLimits& lim, Via* via) {
  for (int k = 0; k + 1 < count; ++k) {
    for (int tries = 0; tries < kViaBackoffSteps && plan_segment(via[k], via[k + 1], lim).time_s >= kInfeasible_s;
         ++tries) {
      via[k].speed *= kViaBackoff;
      via[k + 1].speed *= kViaBackoff;
    }
  }
  for (int round = 0; round < lim.improve_rounds; ++round) {
    for (int i = 1; i + 1 < count; ++i) {
      if (via[i].dir.isZero()) continue;
      const double keep = via[i].speed;
      const double now = time_around(via, i, lim);
      via[i].speed = std::fmin(keep * (1.0 + kImproveStep), lim.v_max_m_s);
      const double up = time_around(via, i, lim);
      via[i].speed = keep * (1.0 - kImproveStep);
      const double down = time_around(via, i, lim);
      via[i].speed = keep;
      if (up < now && up <= down) via[i].speed = std::fmin(keep * (1.0 + kImproveStep), lim.v_max_m_s);
      if (down < now && down < up) via[i].speed = keep * (1.0 - kImproveStep);
    }
  }
}

/// The pieces of segment a -> b (0-based `k`) into out[n...]; returns the new count.
Result<int> emit_segment(const Via& a, const Via& b, int k, const PassThroughLimits& lim, PlannedPiece* out, int n) {
  const SegmentPlan plan = plan_segment(a, b, lim);
  if (plan.time_s >= kInfeasible_s) {
    return Error{Status::kInvalidArgument, 0, "no cruise speed and transitions meet the limits", 0.0, 0.0, k + 1};
  }
  const Vec3 dir = (b.p - a.p).normalized();
  const double cruise_len = (b.p - a.p).norm() - plan.out_len - plan.in_len;
  ROBOTENIS_ASSIGN_OR_RETURN(out[n].poly, transition(a, dir, plan.cruise, plan.out_len, true));
  out[n++].segment = k;
  if (cruise_len > kMinLength_m) {
    const Vec3 from = a.p + dir * plan.out_len;
    ROBOTENIS_ASSIGN_OR_RETURN(
        out[n].poly, PolySegment::make(on_line(from, dir, plan.cruise),
                                       on_line(from + dir * cruise_len, dir, plan.cruise), cruise_len / plan.cruise));
    out[n++].segment = k;
  }
  ROBOTENIS_ASSIGN_OR_RETURN(out[n].poly, transition(b, dir, plan.cruise, plan.in_len, false));
  out[n++].segment = k;
  return n;
}

}  // namespace

Result<int> plan_pass_through(const Vec3* wp, int count, const PassThroughLimits& lim, PlannedPiece* out,
                              int out_capacity) {
  ROBOTENIS_TRY(check_input(wp, count, lim, out_capacity));
  Via via[kMaxPassThroughWaypoints];
  init_vias(wp, count, lim, via);
  choose_via_speeds(count, lim, via);
  int n = 0;
  for (int k = 0; k + 1 < count; ++k) {
    ROBOTENIS_ASSIGN_OR_RETURN(n, emit_segment(via[k], via[k + 1], k, lim, out, n));
  }
  return n;
}

}  // namespace robotenis
