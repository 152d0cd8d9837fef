#include "planning/pass_through_motion.hpp"

namespace robotenis {

Result<void> PassThroughMotion::plan(const Vec3* waypoints_m, int count, const PassThroughLimits& limits) {
  count_ = 0;
  segments_ = 0;
  Result<int> n = plan_pass_through(waypoints_m, count, limits, pieces_, capacity_);
  if (!n.ok()) return n.error();
  double t = 0.0;
  for (int i = 0; i < *n; ++i) {
    pieces_[i].start_s = t;
    t += pieces_[i].poly.duration_s();
  }
  count_ = *n;
  segments_ = count - 1;
  return {};
}

int PassThroughMotion::search(double t_s) const {
  // Largest i with start(i) <= t, in [0, count - 1].
  int lo = 0;
  int hi = count_ - 1;
  while (lo < hi) {
    const int mid = (lo + hi + 1) / 2;
    if (pieces_[mid].start_s <= t_s) {
      lo = mid;
    } else {
      hi = mid - 1;
    }
  }
  return lo;
}

int PassThroughMotion::piece_at(double t_s, int hint) const {
  if (count_ == 0) return 0;
  if (hint < 0 || hint >= count_) return search(t_s);
  for (int i = hint; i < count_ && i <= hint + 1; ++i) {
    // Piece i holds [start(i), start(i+1)); the last one also everything after it.
    if (start_s(i) <= t_s && (i == count_ - 1 || t_s < start_s(i + 1))) return i;
  }
  return search(t_s);
}

CartesianSample PassThroughMotion::eval(double t_s, int hint) const {
  if (count_ == 0) return CartesianSample{};
  const int i = piece_at(t_s, hint);
  return pieces_[i].poly.eval(t_s - pieces_[i].start_s);
}

}  // namespace robotenis
