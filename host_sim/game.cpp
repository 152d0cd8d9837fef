#include "host_sim/game.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <memory>
#include <optional>

namespace robotenis::host_sim {

namespace {

constexpr double kRestSpeed_mps = 1e-3;   // the robot at rest: slower than this ...
constexpr double kRestDistance_m = 1e-3;  // ... and this close to the ready point
constexpr int kLeadStep_ms = 20;
constexpr int kLeadMax_ms = 300;
constexpr int kReportLead_ms = 100;
constexpr double kLateMargin_s = 0.01;
constexpr double kPredictionStep_s = 2e-3;

Spread spread(std::vector<double> v) {
  Spread s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto at = [&v](double q) {
    const double pos = q * static_cast<double>(v.size() - 1);
    const auto i = static_cast<std::size_t>(std::floor(pos));
    const std::size_t j = std::min(i + 1, v.size() - 1);
    return v[i] + (pos - static_cast<double>(i)) * (v[j] - v[i]);
  };
  s.median = at(0.5);
  s.p95 = at(0.95);
  return s;
}

/// The player's estimate as it stood at a tick: to predict the hit from.
struct Snapshot {
  double t_s = 0.0;
  bool tracking = false;
  game::BallState state{};
  double state_t_s = 0.0;
};

class GameSource final : public TargetSource {
 public:
  GameSource(const RobotParams& params, const PlayOptions& o, PlaySummary& summary, std::vector<PlayLogRow>* log)
      : params_(params), o_(o), summary_(summary), log_(log) {}

  Result<void> build() {
    ROBOTENIS_TRY(game::validate(o_.scene));
    ROBOTENIS_ASSIGN_OR_RETURN(launcher_, Launcher::make(o_.scene, o_.serve, o_.seed));
    ROBOTENIS_ASSIGN_OR_RETURN(world_, BallWorld::make(o_.scene, o_.world));
    // The cameras' own engine: the noise does not change with the number of serves drawn.
    ROBOTENIS_ASSIGN_OR_RETURN(cameras_, CameraSim::make(o_.scene, o_.cameras, o_.seed ^ 0x5eedca3e7aULL));
    player_ = std::make_unique<game::Player>();
    return {};
  }

  Result<void> attach(ControllerStack& stack) override {
    ROBOTENIS_TRY(player_->configure(o_.scene, params_, o_.player, stack.controller()));
    const Status added = player_->add_tasks(stack.scheduler());
    if (added != Status::kOk) return make_error(added, "the player's tasks do not fit the scheduler");
    scheduler_ = &stack.scheduler();
    return {};
  }

  void before_tick(const TickView& view, Controller& controller) override {
    (void)controller;
    if (!view.ready) return;
    const double t = view.motion_time_s;
    last_t_ = t;
    const PlantTruth& truth = view.truth;
    const Vec3 paddle = o_.scene.frames.point_to_table(truth.p_m + o_.scene.paddle.offset_B);
    const Vec3 paddle_v = game::FrameParams::vector_to_table(truth.v_mps);
    const bool at_rest = truth.v_mps.norm() < kRestSpeed_mps && (truth.p_m - o_.ready_m).norm() < kRestDistance_m;
    row_ = PlayLogRow{};
    row_.t_s = t;
    // The world up to this tick, the paddle moving from where it was at the last one.
    if (started_world_) {
      const std::size_t before = world_->events().size();
      (void)step_with_cameras(*world_, *cameras_, t, last_paddle_, last_paddle_v_);
      for (std::size_t i = before; i < world_->events().size(); ++i) note_event(world_->events()[i]);
    } else {
      started_world_ = true;
    }
    last_paddle_ = paddle;
    last_paddle_v_ = paddle_v;
    if (serving_) track_closest(paddle);
    // The detections delivered by now, to the board's receiver.
    game::Detection d[16];
    const std::size_t n = cameras_->poll(t, d, 16);
    for (std::size_t i = 0; i < n; ++i) {
      if (!player_->detections().push(d[i])) ++dropped_detections_;
    }
    // Serves: the next one once the last is over and the robot rests at the ready point.
    // A serve is over once its outcome is decided (and logged a little longer), or the ball is dead.
    if (serving_ && decided_at_ < 0.0 && world_->outcome() != ServeOutcome::kInPlay) decided_at_ = t;
    const bool decided = decided_at_ >= 0.0 && t - decided_at_ >= o_.after_outcome_s;
    if (serving_ && (decided || !world_->alive() || t - serve_t0_ > o_.serve_timeout_s) && at_rest) finish_serve(t);
    if (!serving_ && served_ < o_.serves) {
      if (!at_rest) {
        rest_since_ = -1.0;
      } else if (rest_since_ < 0.0) {
        rest_since_ = t;
      } else if (t - rest_since_ >= o_.rest_before_serve_s) {
        start_serve(t);
      }
    }
    row_.paddle = {paddle.x(), paddle.y(), paddle.z()};
  }

  void after_tick(const TickView& view, const ControllerTelemetry& tm, Controller& controller, LogRow* row) override {
    (void)tm;
    (void)row;
    TargetEvent e;
    while (controller.target_events().pop(e)) {
      if (!serving_ || e.id < first_target_id_) continue;
      if (e.verdict == TargetVerdict::kAccepted) {
        ++current_.targets_accepted;
        last_accepted_arrival_ = accepted_arrival(e.id);
      }
      if (e.verdict == TargetVerdict::kRejected) {
        ++current_.targets_rejected;
        const auto why = static_cast<std::size_t>(e.reason);
        if (why < summary_.target_rejections.size()) ++summary_.target_rejections[why];
      }
    }
    if (!view.ready || served_ == 0) return;
    const double t = view.motion_time_s;
    // The player's estimate at this tick, for the log and the prediction errors.
    const game::BallEstimator& est = player_->estimator();
    Snapshot s;
    s.t_s = t;
    s.tracking = est.tracking();
    if (s.tracking) {
      s.state = est.state();
      s.state_t_s = est.time_s();
    }
    if (serving_) {
      snapshots_.push_back(s);
      if (snapshots_.size() > kSnapshots) snapshots_.pop_front();
      note_sent();
    }
    if (log_ != nullptr) {
      const game::BallState& b = world_->ball();
      row_.ball = {b.p.x(), b.p.y(), b.p.z(), b.v.x(), b.v.y(), b.v.z(), b.w.x(), b.w.y(), b.w.z()};
      row_.serve = served_;
      if (s.tracking) {
        const game::BallState e_now = predict(s, t);
        row_.est_valid = true;
        row_.est = {e_now.p.x(), e_now.p.y(), e_now.p.z()};
      }
      log_->push_back(row_);
    }
  }

  bool over() const override { return served_ >= o_.serves && !serving_; }

  double horizon_s() const override {
    return static_cast<double>(o_.serves) * (o_.serve_timeout_s + o_.rest_before_serve_s + 1.0) + 1.0;
  }

  void report(SimSummary& s) override {
    (void)s;
    if (serving_) finish_serve(last_t_);
    PlaySummary& p = summary_;
    p.serves = served_;
    std::vector<double> prediction, offset, landing;
    std::vector<std::vector<double>> by_lead(kLeadMax_ms / kLeadStep_ms + 1);
    for (const ServeResult& r : p.serve_results) {
      p.reachable += r.reachable ? 1 : 0;
      p.hits += r.hit ? 1 : 0;
      if (r.hit) offset.push_back(r.hit_offset_mm);
      if (r.landed) landing.push_back(r.landing_error_mm);
      if (r.prediction_error_mm >= 0.0) prediction.push_back(r.prediction_error_mm);
      if (r.outcome == "return") ++p.returns;
      if (r.outcome == "late") ++p.late;
      if (r.outcome == "missed") ++p.missed;
      if (r.outcome == "net") ++p.net;
      if (r.outcome == "out") ++p.out;
      if (r.outcome == "unreachable") ++p.unreachable;
      if (r.outcome == "rejected") ++p.rejected;
    }
    for (const auto& [lead, err] : lead_errors_) by_lead[static_cast<std::size_t>(lead / kLeadStep_ms)].push_back(err);
    p.return_rate = p.reachable > 0 ? static_cast<double>(p.returns) / static_cast<double>(p.reachable) : 0.0;
    p.prediction_error_mm = spread(prediction);
    p.hit_offset_mm = spread(offset);
    p.landing_error_mm = spread(landing);
    for (std::size_t i = 0; i < by_lead.size(); ++i) {
      p.prediction_error_by_lead.push_back({static_cast<int>(i) * kLeadStep_ms, spread(by_lead[i])});
    }
    p.player = player_->counters();
    p.detections_dropped = dropped_detections_;
    for (std::size_t i = 0; i < scheduler_->task_count(); ++i) {
      const std::string name = scheduler_->task_name(i);
      const double max_us = static_cast<double>(scheduler_->task_stats(i)->exec.max_ns) / 1000.0;
      if (name == "ball") p.estimator_us_max = max_us;
      if (name == "hit") p.planner_us_max = max_us;
    }
  }

 private:
  static constexpr std::size_t kSnapshots = 1024;  // ticks of estimates kept (> the longest lead)

  game::BallState predict(const Snapshot& s, double t) const {
    const double dt = t - s.state_t_s;
    return dt > 0.0 ? game::fly_over_table(o_.scene, s.state, dt, kPredictionStep_s) : s.state;
  }

  void start_serve(double t) {
    Result<Serve> serve = launcher_->draw();
    if (!serve.ok()) {
      // The distribution cannot produce a serve: end the game here (reported by the serve count).
      std::fprintf(stderr, "play: serve %d not drawn: %s\n", served_ + 1, serve.error().context.data());
      served_ = o_.serves;
      return;
    }
    world_->serve(serve->initial, t);
    ++served_;
    serving_ = true;
    serve_t0_ = t;
    rest_since_ = -1.0;
    current_ = ServeResult{};
    current_.serve = served_;
    current_.reachable = reachable(o_.scene, params_.limits, serve->initial, t);
    first_target_id_ = player_->last_target_id() + 1;
    sent_before_ = player_->counters().targets_sent;
    sent_arrivals_.clear();
    last_accepted_arrival_ = -1.0;
    closest_m_ = 1e9;
    closest_t_ = t;
    snapshots_.clear();
    decided_at_ = -1.0;
    row_.event = to_string(WorldEvent::kServe);
  }

  /// The arrival time of a target the player sent (the player keeps only its last plan: the arrivals are noted
  /// as they are sent).
  double accepted_arrival(std::uint32_t id) const {
    for (const auto& [sent_id, t] : sent_arrivals_) {
      if (sent_id == id) return t;
    }
    return -1.0;
  }

  void note_sent() {
    const game::PlayerCounters& c = player_->counters();
    if (c.targets_sent - sent_before_ > current_.targets_sent) {
      current_.targets_sent = static_cast<std::uint32_t>(c.targets_sent - sent_before_);
      sent_arrivals_.emplace_back(player_->last_target_id(), player_->last_sent().t_hit_s);
    }
  }

  void track_closest(const Vec3& paddle) {
    const double d = (world_->ball().p - paddle).norm();
    if (d < closest_m_) {
      closest_m_ = d;
      closest_t_ = world_->t();
    }
  }

  void note_event(const WorldEventRecord& e) {
    if (e.kind != WorldEvent::kServe) row_.event = to_string(e.kind);
    if (e.kind == WorldEvent::kHit) measure_prediction(e);
  }

  /// The player's prediction of the ball at the hit, made `lead` before it, against the truth there.
  void measure_prediction(const WorldEventRecord& hit) {
    for (int lead = 0; lead <= kLeadMax_ms; lead += kLeadStep_ms) {
      const double t_made = hit.t_s - 1e-3 * lead;
      const Snapshot* s = nullptr;
      for (const Snapshot& x : snapshots_) {
        if (x.t_s <= t_made + 1e-9) s = &x;
      }
      if (s == nullptr || !s->tracking) continue;
      const double err_mm = 1000.0 * (predict(*s, hit.t_s).p - hit.p_T).norm();
      lead_errors_.emplace_back(lead, err_mm);
      if (lead == kReportLead_ms) current_.prediction_error_mm = err_mm;
    }
  }

  void finish_serve(double t) {
    (void)t;
    ServeResult& r = current_;
    r.hit = world_->was_hit();
    if (r.hit) {
      r.hit_t_s = world_->hit_t_s();
      r.hit_offset_mm = 1000.0 * world_->hit_offset_m();
    }
    r.landed = world_->landed_opponent();
    if (r.landed) {
      const Vec3& l = world_->landing_T();
      r.landing = {l.x(), l.y()};
      r.landing_error_mm = 1000.0 * std::hypot(l.x() - o_.scene.aim_T.x(), l.y() - o_.scene.aim_T.y());
    }
    switch (world_->outcome()) {
      case ServeOutcome::kReturn: r.outcome = "return"; break;
      case ServeOutcome::kNet: r.outcome = "net"; break;
      case ServeOutcome::kOut:
      case ServeOutcome::kLandOwn: r.outcome = "out"; break;
      case ServeOutcome::kMiss:
      case ServeOutcome::kInPlay:
        if (!r.reachable) {
          r.outcome = "unreachable";
        } else if (r.targets_accepted == 0) {
          r.outcome = "rejected";  // no target flown: refused, or none planned
        } else if (last_accepted_arrival_ > 0.0 && closest_t_ < last_accepted_arrival_ - kLateMargin_s) {
          r.outcome = "late";  // the ball went by before the paddle was due there
        } else {
          r.outcome = "missed";
        }
        break;
    }
    summary_.serve_results.push_back(r);
    serving_ = false;
  }

  const RobotParams& params_;
  const PlayOptions& o_;
  PlaySummary& summary_;
  std::vector<PlayLogRow>* log_;
  std::optional<Launcher> launcher_;
  std::optional<BallWorld> world_;
  std::optional<CameraSim> cameras_;
  std::unique_ptr<game::Player> player_;
  const Scheduler* scheduler_ = nullptr;
  PlayLogRow row_{};
  bool started_world_ = false;
  Vec3 last_paddle_ = Vec3::Zero(), last_paddle_v_ = Vec3::Zero();
  int served_ = 0;
  bool serving_ = false;
  double serve_t0_ = 0.0, rest_since_ = -1.0, last_t_ = 0.0;
  ServeResult current_{};
  std::uint32_t first_target_id_ = 1;
  std::uint64_t sent_before_ = 0;
  std::vector<std::pair<std::uint32_t, double>> sent_arrivals_;
  double last_accepted_arrival_ = -1.0;
  double closest_m_ = 1e9, closest_t_ = 0.0;
  double decided_at_ = -1.0;
  std::deque<Snapshot> snapshots_;
  std::vector<std::pair<int, double>> lead_errors_;
  std::uint64_t dropped_detections_ = 0;
};

}  // namespace

Result<void> run_play(const RobotParams& params, const PlayOptions& options, PlaySummary& summary,
                      std::vector<PlayLogRow>* log) {
  summary = PlaySummary{};
  if (options.serves < 1) return make_error(Status::kInvalidArgument, "--serves: at least 1");
  auto source = std::make_unique<GameSource>(params, options, summary, log);
  ROBOTENIS_TRY(source->build());
  SimOptions sim = options.sim;
  sim.record_log = false;
  if (log != nullptr) {
    log->clear();
    log->reserve(static_cast<std::size_t>(source->horizon_s() / params.control_period_s) / 2);
  }
  return run_target_simulation(params, options.ready_m, *source, sim, summary.sim, nullptr);
}

Result<void> write_play_log_csv(const std::string& path, const std::vector<PlayLogRow>& log) {
  return write_file_whole(path, [&log](FILE* f) {
    std::fputs(
        "t,ball_x,ball_y,ball_z,ball_vx,ball_vy,ball_vz,ball_wx,ball_wy,ball_wz,est_x,est_y,est_z,paddle_x,paddle_y,"
        "paddle_z,serve,event\n",
        f);
    for (const PlayLogRow& r : log) {
      std::fprintf(f, "%.4f", r.t_s);
      for (double v : r.ball) std::fprintf(f, ",%.6g", v);
      if (r.est_valid) {
        std::fprintf(f, ",%.6g,%.6g,%.6g", r.est[0], r.est[1], r.est[2]);
      } else {
        std::fputs(",,,", f);
      }
      std::fprintf(f, ",%.6g,%.6g,%.6g,%d,%s\n", r.paddle[0], r.paddle[1], r.paddle[2], r.serve, r.event);
    }
  });
}

}  // namespace robotenis::host_sim
