#include "planning/target_planner.hpp"

#include <cmath>
#include <cstring>

namespace robotenis {
namespace {

// The way back: the first guess of its duration from the rest-to-rest 4-5-6-7
// profile over the distance (T = max(2.1875 D / v, sqrt(7.5131884 D / a))),
// and the time to take out the velocity it starts with at the acceleration limit.
constexpr double kRestVelocityFactor = 35.0 / 16.0;
constexpr double kRestAccelFactor = 7.5131884;
constexpr double kBrakeFactor = 2.0;
constexpr double kShortestBack_s = 0.02;
// Bracketing by doubling or halving, then bisection: at most this many limit checks.
constexpr int kBracketSteps = 8;
constexpr int kBisections = 10;
constexpr double kBracketFactor = 2.0;
// Samples a piece is checked at during the search (its bound between samples covers the rest).
constexpr double kSearchSamples = 64.0;
// A way back that needs more torque than allowed is flown slower, at most this many times.
constexpr int kStretchRounds = 3;
constexpr double kStretchFactor = 1.3;
// Times within this of a tick count as on it.
constexpr double kTickEpsilon = 1e-9;
constexpr double kHalf = 0.5;

bool finite(const Vec3& v) { return v.allFinite(); }

BoundaryState rest_at(const Vec3& p) {
  BoundaryState s;
  s.p_m = p;
  return s;
}

}  // namespace

Result<void> validate(const TargetPlannerConfig& c) {
  if (!(c.v_max_m_s > 0.0) || !std::isfinite(c.v_max_m_s)) {
    return make_error(Status::kInvalidArgument, "target speed limit must be > 0 (got %g m/s)", c.v_max_m_s);
  }
  if (!(c.a_max_m_s2 > 0.0) || !std::isfinite(c.a_max_m_s2)) {
    return make_error(Status::kInvalidArgument, "target acceleration limit must be > 0 (got %g m/s^2)", c.a_max_m_s2);
  }
  if (c.min_lead_ticks < 1) {
    return make_error(Status::kInvalidArgument, "target minimum lead must be at least 1 tick (got %d)",
                      c.min_lead_ticks);
  }
  if (!(c.horizon_s > 0.0) || c.horizon_s > kMaxSegmentDuration_s) {
    return make_error(Status::kInvalidArgument, "target horizon must be in (0, 600] s (got %g s)", c.horizon_s);
  }
  if (!(c.torque_margin > 0.0) || c.torque_margin > 1.0) {
    return make_error(Status::kInvalidArgument, "target torque margin must be in (0, 1] (got %g)", c.torque_margin);
  }
  if (!(c.check_spacing_s > 0.0) || !std::isfinite(c.check_spacing_s)) {
    return make_error(Status::kInvalidArgument, "target check spacing must be > 0 (got %g s)", c.check_spacing_s);
  }
  if (!(c.validation_spacing_s > 0.0) || !std::isfinite(c.validation_spacing_s)) {
    return make_error(Status::kInvalidArgument, "target validation spacing must be > 0 (got %g s)",
                      c.validation_spacing_s);
  }
  return {};
}

// ---------------------------------------------------------------- TargetPlan

void TargetPlan::set_hold(const Vec3& p_m, double duration_s) {
  const Result<PolySegment> rest = PolySegment::rest_to_rest(p_m, p_m, duration_s);
  pieces_[0] = rest.ok() ? *rest : PolySegment{};
  pieces_[1] = PolySegment{};
  rest_ = p_m;
  count_ = 1;
  ends_at_rest_ = true;
}

void TargetPlan::set_piece(const PolySegment& piece) {
  pieces_[0] = piece;
  pieces_[1] = PolySegment{};
  rest_ = piece.end();
  count_ = 1;
  ends_at_rest_ = false;
}

void TargetPlan::set(const PolySegment& to_target, const PolySegment& back, const Vec3& rest_m) {
  pieces_[0] = to_target;
  pieces_[1] = back;
  rest_ = rest_m;
  ends_at_rest_ = true;
  count_ = kTargetPlanPieces;
}

double TargetPlan::duration_s() const {
  double d = 0.0;
  for (int i = 0; i < count_; ++i) d += pieces_[static_cast<std::size_t>(i)].duration_s();
  return d;
}

double TargetPlan::piece_start_s(int i) const {
  double t = 0.0;
  for (int k = 0; k < i && k < count_; ++k) t += pieces_[static_cast<std::size_t>(k)].duration_s();
  return t;
}

int TargetPlan::piece_at(double t_s, int /*hint*/) const {
  if (count_ < kTargetPlanPieces) return 0;
  return t_s < pieces_[0].duration_s() ? 0 : 1;
}

CartesianSample TargetPlan::eval(double t_s, int hint) const {
  if (count_ < 1) return CartesianSample{};
  if (t_s >= duration_s() && ends_at_rest_) {
    CartesianSample rest;
    rest.p_m = end_point();
    return rest;
  }
  const int i = piece_at(t_s, hint);
  return pieces_[static_cast<std::size_t>(i)].eval(t_s - piece_start_s(i));
}

// ------------------------------------------------------------- TargetPlanner

TargetPlanner::TargetPlanner(const RobotParams& params, const TargetPlannerConfig& config)
    : kin_(params), config_(config), period_s_(params.control_period_s) {}

void TargetPlanner::begin(const Vec3& ready_m, std::uint64_t origin_tick) {
  ready_ = ready_m;
  origin_tick_ = origin_tick;
  for (TargetPlan& p : plans_) p.set_hold(ready_m, period_s_);
  start_tick_ = {origin_tick, origin_tick};
  in_force_ = 0;
  last_error_ = Error{};
}

double TargetPlanner::motion_time_s(std::uint64_t tick) const {
  return tick > origin_tick_ ? static_cast<double>(tick - origin_tick_) * period_s_ : 0.0;
}

CartesianSample TargetPlanner::desired_at(std::uint64_t tick) const {
  const std::uint64_t start = in_force_start_tick();
  // The same expression as the trajectory task's, so that the state planned from is the one it would fly.
  const double tau = tick > start ? static_cast<double>(tick - start) * period_s_ : 0.0;
  return in_force().eval(tau, 0);
}

TargetRejection TargetPlanner::reject(TargetRejection reason, const char* what, double value, double limit,
                                      int segment) {
  last_error_ = Error{Status::kInvalidArgument, 0, what, value, limit, segment};
  return reason;
}

TargetRejection TargetPlanner::check_request(const TargetRequest& t, std::uint64_t tick) const {
  if (!finite(t.p_m) || !finite(t.v_m_s) || !std::isfinite(t.t_arrive_s)) return TargetRejection::kInvalid;
  const double lead = t.t_arrive_s - motion_time_s(tick);
  if (!(lead > kTickEpsilon)) return TargetRejection::kNotInFuture;
  if (lead < static_cast<double>(config_.min_lead_ticks) * period_s_ - kTickEpsilon) return TargetRejection::kTooSoon;
  // The way there starts at the next tick: it must last a part of a period at least.
  if (t.t_arrive_s - motion_time_s(tick + 1) < kHalf * period_s_) return TargetRejection::kTooSoon;
  if (lead > config_.horizon_s) return TargetRejection::kTooFar;
  return TargetRejection::kNone;
}

bool TargetPlanner::within_limits(const PolySegment& piece, double spacing_s) const {
  return piece.within_limits(spacing_s, config_.v_max_m_s, config_.a_max_m_s2);
}

double TargetPlanner::check_spacing(double duration_s) const {
  return std::fmin(config_.check_spacing_s, duration_s / kSearchSamples);
}

TargetRejection TargetPlanner::check_peaks(const PolySegment& piece, int segment) {
  // At the spacing the search for the way back used: a short piece that the
  // search found within the limits must not fail a coarser check's looser bound.
  const SegmentPeaks pk = piece.peaks(check_spacing(piece.duration_s()));
  if (pk.speed_bound_m_s > config_.v_max_m_s) {
    return reject(TargetRejection::kSpeedLimit, "speed along the plan above the limit [m/s]", pk.speed_bound_m_s,
                  config_.v_max_m_s, segment);
  }
  if (pk.accel_bound_m_s2 > config_.a_max_m_s2) {
    return reject(TargetRejection::kAccelLimit, "acceleration along the plan above the limit [m/s^2]",
                  pk.accel_bound_m_s2, config_.a_max_m_s2, segment);
  }
  return TargetRejection::kNone;
}

Result<double> TargetPlanner::shortest_back_s(const BoundaryState& from) const {
  const BoundaryState to = rest_at(ready_);
  const double d = (ready_ - from.p_m).norm();
  double guess =
      std::fmax(kRestVelocityFactor * d / config_.v_max_m_s, std::sqrt(kRestAccelFactor * d / config_.a_max_m_s2));
  guess = std::fmax(std::fmax(guess, kBrakeFactor * from.v_m_s.norm() / config_.a_max_m_s2), kShortestBack_s);
  const auto fits = [&](double T) {
    const Result<PolySegment> s = PolySegment::make(from, to, T);
    return s.ok() && within_limits(*s, check_spacing(T));
  };
  // Bracket [lo, hi]: hi within the limits, lo not (or the shortest tried).
  double hi = guess;
  double lo = guess;
  if (fits(guess)) {
    for (int k = 0; k < kBracketSteps && lo > kShortestBack_s && fits(lo / kBracketFactor); ++k) lo /= kBracketFactor;
    hi = lo;
    lo /= kBracketFactor;
  } else {
    int k = 0;
    for (; k < kBracketSteps && !fits(hi * kBracketFactor); ++k) hi *= kBracketFactor;
    if (k == kBracketSteps) return Error{Status::kInvalidArgument, 0, "no way back to rest within the limits"};
    lo = hi;
    hi *= kBracketFactor;
  }
  for (int k = 0; k < kBisections; ++k) {
    const double mid = kHalf * (lo + hi);
    (fits(mid) ? hi : lo) = mid;
  }
  return hi;  // fits(hi) held: every hi above was checked
}

TargetRejection TargetPlanner::validate_piece(const PolySegment& piece, int segment) {
  // In the candidate's buffer: the plan in force is never written.
  TargetPlan& scratch = plans_[static_cast<std::size_t>(1 - in_force_)];
  scratch.set_piece(piece);
  MotionCheckOptions o;
  o.sample_period_s = config_.validation_spacing_s;
  o.torque_margin = config_.torque_margin;
  const Result<void> v = validate_path(scratch, kin_, o);
  if (v.ok()) return TargetRejection::kNone;
  last_error_ = v.error();
  last_error_.index = segment;
  return rejection_of(last_error_);
}

TargetRejection TargetPlanner::plan(const TargetRequest& target, std::uint64_t tick) {
  last_error_ = Error{};
  const TargetRejection early = check_request(target, tick);
  if (early != TargetRejection::kNone) return early;
  const Result<void> inside = kin_.check_workspace(target.p_m);
  if (!inside.ok()) {
    last_error_ = inside.error();
    last_error_.index = 1;
    return TargetRejection::kOutsideWorkspace;
  }
  const CartesianSample now = desired_at(tick + 1);
  const BoundaryState from{now.p_m, now.v_m_s, now.a_m_s2, now.j_m_s3};
  BoundaryState at;
  at.p_m = target.p_m;
  at.v_m_s = target.v_m_s;
  const Result<PolySegment> there = PolySegment::make(from, at, target.t_arrive_s - motion_time_s(tick + 1));
  if (!there.ok()) return reject(TargetRejection::kInvalid, there.error().what, 0.0, 0.0, 1);
  TargetRejection r = check_peaks(*there, 1);
  if (r == TargetRejection::kNone) r = validate_piece(*there, 1);
  if (r != TargetRejection::kNone) return r;
  // The way back, validated on its own (each piece is checked from end to end,
  // so the two checks are the whole plan's); slowed if the drives need it.
  const Result<double> shortest = shortest_back_s(at);
  if (!shortest.ok()) return reject(TargetRejection::kAccelLimit, shortest.error().what, 0.0, 0.0, 2);
  const BoundaryState rest = rest_at(ready_);
  Result<PolySegment> back = Error{Status::kInvalidArgument, 0, "no way back"};
  double stretch = 1.0;
  for (int round = 0;; ++round, stretch *= kStretchFactor) {
    back = PolySegment::make(at, rest, *shortest * stretch);
    if (!back.ok()) return reject(TargetRejection::kAccelLimit, back.error().what, 0.0, 0.0, 2);
    // Unstretched, it is the very piece the search found within the limits
    // (the same check, at the same spacing): only a stretched one is checked again.
    r = round == 0 ? TargetRejection::kNone : check_peaks(*back, 2);
    if (r == TargetRejection::kNone) r = validate_piece(*back, 2);
    if (r != TargetRejection::kDriveLimit || round + 1 >= kStretchRounds) break;
  }
  if (r != TargetRejection::kNone) return r;
  plans_[static_cast<std::size_t>(1 - in_force_)].set(*there, *back, ready_);
  in_force_ = 1 - in_force_;
  start_tick_[static_cast<std::size_t>(in_force_)] = tick + 1;
  return TargetRejection::kNone;
}

TargetRejection rejection_of(const Error& e) {
  switch (e.code) {
    case Status::kOk: return TargetRejection::kNone;
    case Status::kOutsideWorkspace: return TargetRejection::kOutsideWorkspace;
    case Status::kUnreachable:
    case Status::kNearSingular: return TargetRejection::kNoKinematics;
    case Status::kJointLimit:
      // validate_path's joint-rate check names the drive's velocity limit.
      return std::strstr(e.what, "velocity") != nullptr ? TargetRejection::kDriveLimit : TargetRejection::kNoKinematics;
    case Status::kDriveLimit: return TargetRejection::kDriveLimit;
    default: return TargetRejection::kInvalid;
  }
}

}  // namespace robotenis
