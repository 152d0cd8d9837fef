#include "host_sim/world/ball_world.hpp"

#include <cmath>

namespace robotenis::host_sim {

namespace {

bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

constexpr double kLocate_s = 1e-9;  // events are located to this

}  // namespace

const char* to_string(WorldEvent e) {
  switch (e) {
    case WorldEvent::kServe: return "serve";
    case WorldEvent::kBounce: return "bounce";
    case WorldEvent::kHit: return "hit";
    case WorldEvent::kLandOpponent: return "land_opponent";
    case WorldEvent::kLandOwn: return "land_own";
    case WorldEvent::kNet: return "net";
    case WorldEvent::kMiss: return "miss";
  }
  return "?";
}

const char* to_string(ServeOutcome o) {
  switch (o) {
    case ServeOutcome::kInPlay: return "in_play";
    case ServeOutcome::kReturn: return "return";
    case ServeOutcome::kNet: return "net";
    case ServeOutcome::kOut: return "out";
    case ServeOutcome::kLandOwn: return "land_own";
    case ServeOutcome::kMiss: return "miss";
  }
  return "?";
}

Result<void> BallWorldParams::validate() const {
  if (!(step_s > 0.0 && step_s <= 0.01)) {
    return Error{Status::kInvalidArgument, 0, "world.step_s must be in (0, 0.01] [s]", step_s, 0.01, 0};
  }
  const game::TableParams t{};
  if (!(scene_half_length_m > 0.5 * t.length_m) || !std::isfinite(scene_half_length_m)) {
    return Error{Status::kInvalidArgument,
                 0,
                 "world.scene_half_length_m must exceed half the table's length [m]",
                 scene_half_length_m,
                 0.5 * t.length_m,
                 0};
  }
  if (!(scene_half_width_m > 0.5 * t.width_m) || !std::isfinite(scene_half_width_m)) {
    return Error{Status::kInvalidArgument,
                 0,
                 "world.scene_half_width_m must exceed half the table's width [m]",
                 scene_half_width_m,
                 0.5 * t.width_m,
                 0};
  }
  if (!(scene_height_m > t.net_height_m) || !std::isfinite(scene_height_m)) {
    return Error{Status::kInvalidArgument, 0, "world.scene_height_m must exceed the net's height [m]", scene_height_m,
                 t.net_height_m,           0};
  }
  return {};
}

Result<BallWorld> BallWorld::make(const game::GameScene& scene, const BallWorldParams& params) {
  ROBOTENIS_TRY(game::validate(scene));
  ROBOTENIS_TRY(params.validate());
  if (!(params.scene_half_length_m > 0.5 * scene.table.length_m &&
        params.scene_half_width_m > 0.5 * scene.table.width_m)) {
    return make_error(Status::kInvalidArgument, "world: the scene's bounds must contain the scene's table");
  }
  BallWorld w;
  w.scene_ = scene;
  w.params_ = params;
  w.normal_T_ = game::FrameParams::vector_to_table(scene.paddle.normal_B).normalized();
  return w;
}

void BallWorld::serve(const game::BallState& s, double t_s) {
  ball_ = s;
  t_ = t_s;
  served_ = true;
  alive_ = true;
  outcome_ = ServeOutcome::kInPlay;
  events_.clear();
  bounces_ = 0;
  hit_ = false;
  hit_t_s_ = 0.0;
  hit_offset_m_ = 0.0;
  hit_v_ = Vec3::Zero();
  landed_ = false;
  landing_T_ = Vec3::Zero();
  landing_t_s_ = 0.0;
  record(WorldEvent::kServe);
}

void BallWorld::record(WorldEvent e) { events_.push_back(WorldEventRecord{e, t_, ball_.p}); }

void BallWorld::decide(ServeOutcome o) {
  if (outcome_ == ServeOutcome::kInPlay) outcome_ = o;
}

void BallWorld::stop() {
  alive_ = false;
  ball_.v = Vec3::Zero();
  ball_.w = Vec3::Zero();
}

// Each gap falls from > 0 to <= 0 when its event happens.
double BallWorld::gap(int k, const game::BallState& s, double t) const {
  const game::TableParams& tab = scene_.table;
  const double r = scene_.ball.radius_m;
  const Vec3& p = s.p;
  switch (k) {
    case kTable:  // the surface, only over the table (and not from below it)
      return game::over_table(tab, p) && p.z() > -r ? p.z() - r : 1.0;
    case kNetPlane:  // the net's plane X = 0, from the side the sub-step starts on
      return net_side_ * p.x();
    case kPaddle: {
      if (outcome_ != ServeOutcome::kInPlay || hit_) return 1.0;
      const Vec3 d = p - (paddle_c_ + (t - step_t0_) * paddle_v_);
      const double along = d.dot(normal_T_);
      const double in_plane = (d - along * normal_T_).norm();
      return in_plane <= scene_.paddle.radius_m && along > -r ? along - r : 1.0;
    }
    case kFloor:  // the ball's centre below Z = 0 beyond the table
      return game::over_table(tab, p) ? 1.0 : p.z();
    case kScene:
      return std::fmin(
          std::fmin(params_.scene_half_length_m - std::fabs(p.x()), params_.scene_half_width_m - std::fabs(p.y())),
          params_.scene_height_m - p.z());
    case kTableEnd:  // a hit ball past the opponent's end line without landing
      return hit_ && outcome_ == ServeOutcome::kInPlay ? 0.5 * tab.length_m - p.x() : 1.0;
    default: return 1.0;
  }
}

void BallWorld::on_event(int k) {
  const game::TableParams& tab = scene_.table;
  const double r = scene_.ball.radius_m;
  const bool deciding = outcome_ == ServeOutcome::kInPlay;
  switch (k) {
    case kTable: {
      ball_ = game::contact(scene_.ball, ball_, Vec3::UnitZ(), Vec3::Zero(), tab.contact).out;
      ++bounces_;
      constexpr double kRest_mps = 0.05;  // a bounce this slow: the ball has come to rest on the table
      if (ball_.v.z() < kRest_mps) stop();
      if (!deciding) break;
      if (hit_) {
        if (ball_.p.x() > 0.0) {
          landed_ = true;
          landing_T_ = Vec3(ball_.p.x(), ball_.p.y(), 0.0);
          landing_t_s_ = t_;
          record(WorldEvent::kLandOpponent);
          decide(ServeOutcome::kReturn);
        } else {
          record(WorldEvent::kLandOwn);
          decide(ServeOutcome::kLandOwn);
        }
      } else {
        record(WorldEvent::kBounce);
        if (bounces_ >= 2) {  // a second bounce before the hit: the serve is lost
          record(WorldEvent::kMiss);
          decide(ServeOutcome::kMiss);
        }
      }
      break;
    }
    case kNetPlane: {
      const bool in_net = ball_.p.z() < tab.net_height_m + r &&
                          std::fabs(ball_.p.y()) <= 0.5 * tab.width_m + tab.net_overhang_m && ball_.p.z() > -r;
      if (!in_net) break;  // over or beside the net
      ball_.p.x() = 0.0;
      stop();
      if (!deciding) break;
      record(WorldEvent::kNet);
      if (hit_) {
        decide(ServeOutcome::kNet);
      } else {
        record(WorldEvent::kMiss);
        decide(ServeOutcome::kMiss);
      }
      break;
    }
    case kPaddle: {
      const Vec3 c = paddle_c_ + (t_ - step_t0_) * paddle_v_;
      const game::ContactOutcome co = game::contact(scene_.ball, ball_, normal_T_, paddle_v_, scene_.paddle.contact);
      if (!(co.normal_impulse_Ns > 0.0)) break;  // leaving the face already
      const Vec3 d = ball_.p - c;
      hit_offset_m_ = (d - d.dot(normal_T_) * normal_T_).norm();
      ball_ = co.out;
      hit_ = true;
      hit_t_s_ = t_;
      hit_v_ = ball_.v;
      record(WorldEvent::kHit);
      break;
    }
    case kFloor:
    case kScene:
      stop();
      if (!deciding) break;
      if (hit_) {
        decide(ServeOutcome::kOut);
      } else {
        record(WorldEvent::kMiss);
        decide(ServeOutcome::kMiss);
      }
      break;
    case kTableEnd: decide(ServeOutcome::kOut); break;
    default: break;
  }
}

Result<int> BallWorld::step(double t_end, const Vec3& paddle_centre_T, const Vec3& paddle_velocity_T) {
  if (!std::isfinite(t_end) || t_end < t_) {
    return Error{Status::kInvalidArgument, 0, "world: step to a time before the world's [s]", t_end, t_, 0};
  }
  if (!finite(paddle_centre_T) || !finite(paddle_velocity_T)) {
    return make_error(Status::kInvalidArgument, "world: a non-finite paddle centre or velocity");
  }
  paddle_c_ = paddle_centre_T;
  paddle_v_ = paddle_velocity_T;
  step_t0_ = t_;
  const std::size_t before = events_.size();
  const game::BallParams& b = scene_.ball;
  // A bounded number of sub-steps and events per call (a ball resting on the table bounces without end).
  for (int guard = 0; alive_ && t_ < t_end && guard < 1000000; ++guard) {
    const double h = std::fmin(params_.step_s, t_end - t_);
    if (!(h > 0.0)) break;
    net_side_ = ball_.p.x() > 0.0 ? 1.0 : (ball_.p.x() < 0.0 ? -1.0 : 0.0);
    const game::BallState next = game::flight_step(b, ball_, h);
    int first = -1;
    double t_first = h;
    for (int k = 0; k < kGaps; ++k) {
      if (!(gap(k, ball_, t_) > 0.0 && gap(k, next, t_ + h) <= 0.0)) continue;
      double lo = 0.0;
      double hi = h;
      for (int i = 0; i < 80 && hi - lo > kLocate_s; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (gap(k, game::flight_step(b, ball_, mid), t_ + mid) > 0.0) {
          lo = mid;
        } else {
          hi = mid;
        }
      }
      if (first < 0 || hi < t_first) {
        first = k;
        t_first = hi;
      }
    }
    if (first < 0) {
      ball_ = next;
      t_ = (h == t_end - t_) ? t_end : t_ + h;
      continue;
    }
    ball_ = game::flight_step(b, ball_, t_first);
    t_ = t_first >= t_end - t_ ? t_end : t_ + t_first;
    on_event(first);
  }
  if (t_ < t_end) t_ = t_end;  // dead or not served: time goes on, the ball stays
  return static_cast<int>(events_.size() - before);
}

bool reachable(const game::GameScene& scene, const Limits& limits, const game::BallState& s, double t_s, Reach* out,
               double sample_s) {
  Reach r;
  const game::FrameParams& f = scene.frames;
  const Vec3 lo_B(limits.workspace_min_m[0], limits.workspace_min_m[1], limits.workspace_min_m[2]);
  const Vec3 hi_B(limits.workspace_max_m[0], limits.workspace_max_m[1], limits.workspace_max_m[2]);
  const Vec3 a = f.point_to_table(lo_B + scene.paddle.offset_B);
  const Vec3 c = f.point_to_table(hi_B + scene.paddle.offset_B);
  r.box_min_T = a.cwiseMin(c);
  r.box_max_T = a.cwiseMax(c);
  if (!(sample_s > 0.0)) sample_s = 1e-4;
  game::BallState x = s;
  int bounces = 0;
  constexpr double kMaxFlight_s = 5.0;
  constexpr double kLowZ_m = 0.05;
  constexpr double kFarX_m = -1.9;
  const int n = static_cast<int>(std::ceil(kMaxFlight_s / sample_s));
  for (int i = 1; i <= n; ++i) {
    x = game::fly_over_table(scene, x, sample_s, sample_s, &bounces);
    const double t = t_s + static_cast<double>(i) * sample_s;
    if (x.p.z() < 0.0 || x.p.x() < kFarX_m) break;
    if (bounces < 1) continue;
    if (x.p.z() < kLowZ_m && x.v.z() < 0.0) break;
    const bool inside = (x.p.array() >= r.box_min_T.array()).all() && (x.p.array() <= r.box_max_T.array()).all();
    if (inside) {
      if (!r.reachable) r.t_first_s = t;
      r.reachable = true;
      r.t_last_s = t;
    }
  }
  if (out != nullptr) *out = r;
  return r.reachable;
}

}  // namespace robotenis::host_sim
