#include "trajectory/trajectory.hpp"

#include <cmath>

namespace robotenis {
namespace {

bool all_finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

// The 4-5-6-7 polynomial s(u) = 35u^4 - 84u^5 + 70u^6 - 20u^7 and its derivatives
// s' = 140 u^3 (1-u)^3, s'' = 420 u^2 (1-u)^2 (1-2u), s''' = 840 u (1-u) (1 - 5u + 5u^2).
constexpr double kS4 = 35.0;
constexpr double kS5 = -84.0;
constexpr double kS6 = 70.0;
constexpr double kS7 = -20.0;
constexpr double kDs = 140.0;
constexpr double kD2s = 420.0;
constexpr double kD3s = 840.0;
constexpr double kD3sRoot = 5.0;  // the 5 of 1 - 5u + 5u^2
/// The peak of |s''| is at u* = (5 - sqrt 5) / 10.
constexpr double kPeakAccelRootA = 5.0;
constexpr double kPeakAccelRootB = 10.0;

// s and its derivatives with respect to u.
struct Profile {
  double s, ds, d2s, d3s;
};

Profile profile(double u) {
  const double u2 = u * u;
  const double u3 = u2 * u;
  const double w = 1.0 - u;
  Profile pr;
  pr.s = u2 * u2 * (kS4 + u * (kS5 + u * (kS6 + kS7 * u)));
  pr.ds = kDs * u3 * w * w * w;
  pr.d2s = kD2s * u2 * w * w * (1.0 - 2.0 * u);
  pr.d3s = kD3s * u * w * (1.0 + u * (-kD3sRoot + kD3sRoot * u));
  return pr;
}

}  // namespace

double peak_acceleration_factor() {
  const double u = (kPeakAccelRootA - std::sqrt(kPeakAccelRootA)) / kPeakAccelRootB;
  return kD2s * u * u * (1.0 - u) * (1.0 - u) * (1.0 - 2.0 * u);
}

Result<Segment> Segment::make(const Vec3& start_m, const Vec3& end_m, double v_max_m_s, double a_max_m_s2) {
  if (!all_finite(start_m) || !all_finite(end_m)) return Error{Status::kInvalidArgument, 0, "waypoint is not finite"};
  if (!std::isfinite(v_max_m_s) || v_max_m_s <= 0.0) {
    return Error{Status::kInvalidArgument, 0, "v_max must be a positive number [m/s]", v_max_m_s, 0.0};
  }
  if (!std::isfinite(a_max_m_s2) || a_max_m_s2 <= 0.0) {
    return Error{Status::kInvalidArgument, 0, "a_max must be a positive number [m/s^2]", a_max_m_s2, 0.0};
  }
  const double length = (end_m - start_m).norm();
  if (!(length > 1e-9)) return Error{Status::kInvalidArgument, 0, "segment has zero length", length, 0.0};
  Segment s;
  s.start_ = start_m;
  s.end_ = end_m;
  const double t_v = kPeakVelocityFactor * length / v_max_m_s;
  const double t_a = std::sqrt(peak_acceleration_factor() * length / a_max_m_s2);
  s.duration_s_ = t_v > t_a ? t_v : t_a;
  if (!(s.duration_s_ <= kMaxSegmentDuration_s)) {
    return Error{Status::kInvalidArgument, 0, "limits too low: the segment would last too long [s]", s.duration_s_,
                 kMaxSegmentDuration_s};
  }
  return s;
}

CartesianSample Segment::eval(double t_s) const {
  CartesianSample out;
  double u = t_s / duration_s_;
  if (!(u > 0.0)) u = 0.0;  // also catches NaN
  if (u > 1.0) u = 1.0;
  const Profile pr = profile(u);
  const Vec3 delta = end_ - start_;
  const double inv_t = 1.0 / duration_s_;
  out.p_m = start_ + delta * pr.s;
  out.v_m_s = delta * (pr.ds * inv_t);
  out.a_m_s2 = delta * (pr.d2s * inv_t * inv_t);
  out.j_m_s3 = delta * (pr.d3s * inv_t * inv_t * inv_t);
  return out;
}

Result<void> Motion::build(const Vec3* waypoints_m, int count, double v_max_m_s, double a_max_m_s2) {
  count_ = 0;
  start_s_[0] = 0.0;
  if (waypoints_m == nullptr || count < 2) {
    return Error{Status::kInvalidArgument, 0, "a motion needs at least 2 waypoints", static_cast<double>(count), 2.0};
  }
  if (count > kMaxWaypoints) {
    return Error{Status::kCapacityExceeded, 0, "too many waypoints", static_cast<double>(count), kMaxWaypoints};
  }
  for (int i = 0; i + 1 < count; ++i) {
    const Result<Segment> s = Segment::make(waypoints_m[i], waypoints_m[i + 1], v_max_m_s, a_max_m_s2);
    if (!s.ok()) {
      Error e = s.error();
      e.index = i + 1;
      count_ = 0;
      return e;
    }
    segments_[static_cast<std::size_t>(i)] = *s;
    start_s_[static_cast<std::size_t>(i) + 1U] = start_s_[static_cast<std::size_t>(i)] + s->duration_s();
    if (!(start_s_[static_cast<std::size_t>(i) + 1U] <= kMaxMotionDuration_s)) {
      count_ = 0;
      return Error{Status::kCapacityExceeded,
                   0,
                   "motion too long: its segments together would last over [s]",
                   start_s_[static_cast<std::size_t>(i) + 1U],
                   kMaxMotionDuration_s,
                   i + 1};
    }
  }
  count_ = count - 1;
  return Error{};
}

Result<Segment> Segment::stretched(double factor) const {
  if (!(factor >= 1.0) || !(factor * duration_s_ <= kMaxSegmentDuration_s)) {
    return Error{Status::kInvalidArgument, 0, "a segment is slowed by a factor >= 1, to at most 600 s", factor, 1.0};
  }
  Segment s = *this;
  s.duration_s_ = factor * duration_s_;
  return s;
}

Result<void> Motion::stretch_segment(int i, double factor) {
  if (i < 0 || i >= count_) return Error{Status::kInvalidArgument, 0, "no such segment", static_cast<double>(i + 1)};
  Result<Segment> s = segments_[static_cast<std::size_t>(i)].stretched(factor);
  if (!s.ok()) {
    Error e = s.error();
    e.index = i + 1;
    return e;
  }
  segments_[static_cast<std::size_t>(i)] = *s;
  for (int k = i; k < count_; ++k) {
    start_s_[static_cast<std::size_t>(k) + 1U] =
        start_s_[static_cast<std::size_t>(k)] + segments_[static_cast<std::size_t>(k)].duration_s();
  }
  return {};
}

int Motion::segment_at(double t_s) const {
  // Largest i with start_s_[i] <= t, in [0, count_ - 1].
  int lo = 0;
  int hi = count_ - 1;
  while (lo < hi) {
    const int mid = (lo + hi + 1) / 2;
    if (start_s_[static_cast<std::size_t>(mid)] <= t_s) {
      lo = mid;
    } else {
      hi = mid - 1;
    }
  }
  return lo;
}

int Motion::segment_at(double t_s, int hint) const {
  if (hint < 0 || hint >= count_) return segment_at(t_s);
  const auto start = [this](int i) { return start_s_[static_cast<std::size_t>(i)]; };
  for (int i = hint; i < count_ && i <= hint + 1; ++i) {
    // Segment i holds [start(i), start(i+1)); the last one also everything after it.
    if (start(i) <= t_s && (i == count_ - 1 || t_s < start(i + 1))) return i;
  }
  return segment_at(t_s);
}

CartesianSample Motion::eval(double t_s) const { return eval(t_s, -1); }

CartesianSample Motion::eval(double t_s, int hint) const {
  if (count_ == 0) return CartesianSample{};
  const int i = segment_at(t_s, hint);
  return segments_[static_cast<std::size_t>(i)].eval(t_s - start_s_[static_cast<std::size_t>(i)]);
}

}  // namespace robotenis
