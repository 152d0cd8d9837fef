#include "planning/poly_segment.hpp"

#include <cmath>

namespace robotenis {
namespace {

constexpr int kEndConditions = 4;  // position, velocity, acceleration, jerk at u = 1
constexpr int kMinSamples = 16;

// The inverse of the matrix that maps coefficients 4..7 to the end conditions
// at u = 1 ([1 1 1 1; 4 5 6 7; 12 20 30 42; 24 60 120 210]), exactly.
// Its first column is the 4-5-6-7 profile: 35, -84, 70, -20.
constexpr double kEndInverse[kEndConditions][kEndConditions] = {
    {35.0, -15.0, 5.0 / 2.0, -1.0 / 6.0},
    {-84.0, 39.0, -7.0, 1.0 / 2.0},
    {70.0, -34.0, 13.0 / 2.0, -1.0 / 2.0},
    {-20.0, 10.0, -2.0, 1.0 / 6.0},
};

bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }
bool finite(const BoundaryState& s) { return finite(s.p_m) && finite(s.v_m_s) && finite(s.a_m_s2) && finite(s.j_m_s3); }

// std::fmax (the larger; a NaN loses), without the library call it is at -O3
// on the host: the scan's inner loop takes eight a sample.
double larger(double a, double b) { return b > a || a != a ? b : a; }  // NOLINT(misc-redundant-expression)

// k! / (k - m)!, the factor of u^(k-m) in the m-th derivative of u^k.
double falling(int k, int m) {
  double f = 1.0;
  for (int i = 0; i < m; ++i) f *= static_cast<double>(k - i);
  return f;
}

}  // namespace

Result<PolySegment> PolySegment::make(const BoundaryState& from, const BoundaryState& to, double duration_s) {
  if (!finite(from) || !finite(to)) return Error{Status::kInvalidArgument, 0, "boundary state is not finite"};
  if (!std::isfinite(duration_s) || !(duration_s > 0.0) || duration_s > kMaxSegmentDuration_s) {
    return Error{Status::kInvalidArgument, 0, "segment duration must be in (0, 600] s", duration_s,
                 kMaxSegmentDuration_s};
  }
  const double T = duration_s;
  PolySegment s;
  s.duration_s_ = T;
  // Derivatives with respect to u are those in time times T^m.
  s.coeff_[0] = from.p_m;
  s.coeff_[1] = from.v_m_s * T;
  s.coeff_[2] = from.a_m_s2 * (T * T / falling(2, 2));
  s.coeff_[3] = from.j_m_s3 * (T * T * T / falling(3, 3));
  std::array<Vec3, kEndConditions> rhs{};
  const Vec3 target[kEndConditions] = {to.p_m, to.v_m_s * T, to.a_m_s2 * (T * T), to.j_m_s3 * (T * T * T)};
  for (int m = 0; m < kEndConditions; ++m) {
    Vec3 known = Vec3::Zero();
    for (int k = m; k < kEndConditions; ++k) known += falling(k, m) * s.coeff_[static_cast<std::size_t>(k)];
    rhs[static_cast<std::size_t>(m)] = target[m] - known;
  }
  for (int r = 0; r < kEndConditions; ++r) {
    Vec3 c = Vec3::Zero();
    for (int m = 0; m < kEndConditions; ++m) c += kEndInverse[r][m] * rhs[static_cast<std::size_t>(m)];
    s.coeff_[static_cast<std::size_t>(kEndConditions) + static_cast<std::size_t>(r)] = c;
  }
  return s;
}

Result<PolySegment> PolySegment::rest_to_rest(const Vec3& start_m, const Vec3& end_m, double duration_s) {
  BoundaryState a;
  a.p_m = start_m;
  BoundaryState b;
  b.p_m = end_m;
  return make(a, b, duration_s);
}

template <std::size_t M>
std::array<Vec3, M> PolySegment::derivatives(double t_s) const {
  double u = duration_s_ > 0.0 ? t_s / duration_s_ : 0.0;
  if (!(u > 0.0)) u = 0.0;  // also catches NaN
  if (u > 1.0) u = 1.0;
  // Horner's rule for the value and the derivatives at once: d[m] = x^(m)(u) / m!
  // (each d[m] depends on d[0..m] only: the derivatives not asked for are not computed).
  std::array<Vec3, M> d{};
  for (Vec3& x : d) x = Vec3::Zero();
  for (int k = kDegree; k >= 0; --k) {
    for (std::size_t m = M - 1; m > 0; --m) d[m] = d[m] * u + d[m - 1];
    d[0] = d[0] * u + coeff_[static_cast<std::size_t>(k)];
  }
  // In time: the m-th derivative is m! d[m] / T^m.
  double scale = 1.0;
  const double inv_t = 1.0 / duration_s_;
  for (std::size_t m = 1; m < M; ++m) {
    scale *= static_cast<double>(m) * inv_t;
    d[m] *= scale;
  }
  return d;
}

CartesianSample PolySegment::eval(double t_s) const {
  constexpr std::size_t kToJerk = 4;
  const std::array<Vec3, kToJerk> d = derivatives<kToJerk>(t_s);
  CartesianSample out;
  out.p_m = d[0];
  out.v_m_s = d[1];
  out.a_m_s2 = d[2];
  out.j_m_s3 = d[3];
  return out;
}

BoundaryState PolySegment::start_state() const {
  const CartesianSample s = eval(0.0);
  return BoundaryState{s.p_m, s.v_m_s, s.a_m_s2, s.j_m_s3};
}

BoundaryState PolySegment::end_state() const {
  const CartesianSample s = eval(duration_s_);
  return BoundaryState{s.p_m, s.v_m_s, s.a_m_s2, s.j_m_s3};
}

Vec3 PolySegment::end() const {
  Vec3 p = Vec3::Zero();
  for (const Vec3& c : coeff_) p += c;
  return p;
}

SegmentPeaks PolySegment::peaks(double spacing_s) const {
  SegmentPeaks pk;
  (void)scan(spacing_s, HUGE_VAL, HUGE_VAL, pk);
  return pk;
}

bool PolySegment::within_limits(double spacing_s, double v_max_m_s, double a_max_m_s2) const {
  SegmentPeaks pk;
  return scan(spacing_s, v_max_m_s, a_max_m_s2, pk) && pk.speed_bound_m_s <= v_max_m_s &&
         pk.accel_bound_m_s2 <= a_max_m_s2;
}

bool PolySegment::scan(double spacing_s, double v_stop, double a_stop, SegmentPeaks& pk) const {
  const double T = duration_s_;
  int n = static_cast<int>(std::ceil(T / spacing_s));
  if (n < kMinSamples) n = kMinSamples;
  const double h = T / n;
  // Bounds over [0, T] of the derivatives above those sampled, from the
  // coefficients: |x^(m)(u)| <= sum_k |c_k| k!/(k-m)! (crude, but it enters times h).
  const double snap_coeff = coefficient_bound(4) / (T * T * T * T);
  const double crackle_coeff = coefficient_bound(5) / (T * T * T * T * T);
  // Samples of |v|, |a|, |j|, |snap|; then |j| and |snap| everywhere within h/2 times the next bound.
  double jerk_max = 0.0;
  double snap_max = 0.0;
  double v_prev = 0.0;
  double a_prev = 0.0;
  double chord_v = 0.0;  // largest max(|v_k|, |v_k+1|) over the intervals
  double chord_a = 0.0;
  for (int i = 0; i <= n; ++i) {
    const Derivatives d = derivatives<kDerivatives>(i * h);
    const double v = d[1].norm();
    const double a = d[2].norm();
    // Every bound is at least its samples: one sample above a limit decides.
    if (v > v_stop || a > a_stop) return false;
    pk.speed_m_s = larger(pk.speed_m_s, v);
    pk.accel_m_s2 = larger(pk.accel_m_s2, a);
    jerk_max = larger(jerk_max, d[3].norm());
    snap_max = larger(snap_max, d[4].norm());
    if (i > 0) {
      chord_v = larger(chord_v, larger(v, v_prev));
      chord_a = larger(chord_a, larger(a, a_prev));
    }
    v_prev = v;
    a_prev = a;
  }
  const double jerk_bound = jerk_max + 0.5 * h * snap_coeff;
  const double snap_bound = snap_max + 0.5 * h * crackle_coeff;
  // A curve lies within h^2/8 max|f''| of its chord between two samples.
  constexpr double kChordFactor = 1.0 / 8.0;
  pk.speed_bound_m_s = chord_v + kChordFactor * h * h * jerk_bound;
  pk.accel_bound_m_s2 = chord_a + kChordFactor * h * h * snap_bound;
  return true;
}

double PolySegment::coefficient_bound(int m) const {
  double b = 0.0;
  for (int k = m; k <= kDegree; ++k) b += falling(k, m) * coeff_[static_cast<std::size_t>(k)].norm();
  return b;
}

}  // namespace robotenis
