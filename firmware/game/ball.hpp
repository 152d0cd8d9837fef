// The ball's flight and its contacts (SPEC section 10), in the table frame T:
// gravity, quadratic drag and the Magnus force in flight, the spin constant
// between contacts; an impulsive contact with a moving plane (the table at
// rest, the paddle at its velocity) with normal restitution and Coulomb
// friction on the contact point's slip, which changes the spin. Shared by the
// simulated world (the truth, at a fine step) and by the firmware's estimator
// and hit planner (their model of it). Allocation-free.
#pragma once

#include "game/scene.hpp"

namespace robotenis::game {

struct BallState {
  Vec3 p = Vec3::Zero();  // centre [m]
  Vec3 v = Vec3::Zero();  // [m/s]
  Vec3 w = Vec3::Zero();  // spin [rad/s]
};

/// The flight's acceleration at velocity `v` with spin `w`. [m/s^2]
Vec3 ball_acceleration(const BallParams& b, const Vec3& v, const Vec3& w);

/// One classical Runge-Kutta step of the flight (no contact) over `dt`.
BallState flight_step(const BallParams& b, const BallState& s, double dt);

/// The flight over `dt` in steps of at most `max_step_s`.
BallState fly(const BallParams& b, const BallState& s, double dt, double max_step_s);

struct ContactOutcome {
  BallState out{};
  bool rolling = false;  // the contact point stopped slipping (static friction)
  double normal_impulse_Ns = 0.0;
};

/// The ball hitting a plane with unit normal `n` (pointing from the surface to
/// the ball) moving at `surface_v`: the normal part of the velocity relative to
/// the surface is reversed and scaled by the restitution; the friction impulse
/// opposes the contact point's slip, at most friction x the normal impulse
/// (sliding), or just what stops the slip (rolling). A ball leaving the surface
/// already (relative normal velocity >= 0) is returned unchanged.
ContactOutcome contact(const BallParams& b, const BallState& in, const Vec3& n, const Vec3& surface_v,
                       const ContactParams& c);

/// fly_until's bisection of a step: at most this many halvings.
inline constexpr int kFlyUntilBisections = 60;

/// Flies `s` for at most `dt` (steps of at most `max_step_s`), stopping at the
/// first instant where `gap(state)` falls from > 0 to <= 0 (a surface reached),
/// located by bisection to 1e-9 s. Returns the time flown; `hit` says whether it
/// stopped on the surface. `gap` is any callable double(const BallState&).
template <class Gap>
double fly_until(const BallParams& b, BallState& s, double dt, double max_step_s, Gap&& gap, bool& hit) {
  hit = false;
  double flown = 0.0;
  while (flown < dt) {
    const double h = (dt - flown) < max_step_s ? (dt - flown) : max_step_s;
    const BallState next = flight_step(b, s, h);
    if (gap(s) > 0.0 && gap(next) <= 0.0) {
      double lo = 0.0, hi = h;  // gap(step(lo)) > 0 >= gap(step(hi))
      for (int i = 0; i < kFlyUntilBisections && hi - lo > 1e-9; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (gap(flight_step(b, s, mid)) > 0.0) {
          lo = mid;
        } else {
          hi = mid;
        }
      }
      s = flight_step(b, s, hi);
      hit = true;
      return flown + hi;
    }
    s = next;
    flown += h;
  }
  return flown;
}

/// Whether the ball's centre lies over the table's surface (|X| <= length/2, |Y| <= width/2).
bool over_table(const TableParams& t, const Vec3& p);

/// The flight over `dt` with the table's bounces (SPEC 10): where the ball
/// reaches the surface (Z = radius) over the table, the contact with the table
/// at rest. Steps of at most `max_step_s`. `bounces`, if given, counts the
/// bounces; `bounced_at_s`, if given, receives the time of the first one
/// from the start (unchanged if none).
BallState fly_over_table(const GameScene& scene, const BallState& s, double dt, double max_step_s,
                         int* bounces = nullptr, double* bounced_at_s = nullptr);

}  // namespace robotenis::game
