// robotenis play: the table-tennis game in the simulation. Serves from the
// launcher, the cameras, the firmware's player (ball estimator and hit planner
// in the controller's scheduler) and the controller in the target mode against
// the simulated robot (host_sim/game.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "config/parse.hpp"
#include "config/robot_file.hpp"
#include "host_sim/game.hpp"
#include "outputs.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "tools/cli/cli_common.hpp"
#include "tools/cli/cli_main.hpp"
#include "tools/cli/plant_cli.hpp"
#include "tools/cli/scene_file.hpp"

namespace robotenis::tools {
namespace {

struct PlayCliOptions {
  std::string robot, scene, json, log, plots, animate, bus = "direct", ready;
  std::string serves = "10", seed = "1";
  std::string kd;  // "" = the default gain
  std::string camera_noise_px, camera_latency_ms, camera_dropout, camera_rate_hz;
  std::string spin_y, spin_z, flight_time, aim;
  PlantOptionText plant;
};

/// "LO,HI" into lo, hi (lo <= hi); the error names `what`.
Result<void> parse_span(const std::string& text, const char* what, double& lo, double& hi) {
  const std::size_t comma = text.find(',');
  if (comma == std::string::npos) {
    return make_error(Status::kInvalidArgument, "%s: expected LO,HI, got '%s'", what, text.c_str());
  }
  ROBOTENIS_ASSIGN_OR_RETURN(const double a, config::parse_number(text.substr(0, comma), what));
  ROBOTENIS_ASSIGN_OR_RETURN(const double b, config::parse_number(text.substr(comma + 1), what));
  if (!(a <= b)) return make_error(Status::kInvalidArgument, "%s: LO must not exceed HI, got '%s'", what, text.c_str());
  lo = a;
  hi = b;
  return {};
}

Result<int> parse_count(const std::string& text, const char* what, int min, int max) {
  ROBOTENIS_ASSIGN_OR_RETURN(const double v, config::parse_number(text, what));
  if (v != std::floor(v) || v < min || v > max) {
    return make_error(Status::kInvalidArgument, "%s: expected a whole number in [%d, %d], got '%s'", what, min, max,
                      text.c_str());
  }
  return static_cast<int>(v);
}

struct PlaySetup {
  RobotParams params;
  host_sim::PlayOptions options;
};

constexpr int kMaxServes = 100000;
constexpr double kMs = 1e-3;

Result<PlaySetup> setup(const PlayCliOptions& o) {
  PlaySetup s;
  ROBOTENIS_ASSIGN_OR_RETURN(s.params, config::load_robot(o.robot));
  ROBOTENIS_ASSIGN_OR_RETURN(const tools::SceneSetup scene, tools::load_scene(o.scene));
  host_sim::PlayOptions& p = s.options;
  p.scene = scene.scene;
  p.serve = scene.serve;
  p.cameras = scene.cameras;
  ROBOTENIS_ASSIGN_OR_RETURN(p.serves, parse_count(o.serves, "--serves", 1, kMaxServes));
  ROBOTENIS_ASSIGN_OR_RETURN(const double seed, config::parse_nonnegative(o.seed, "--seed"));
  if (seed != std::floor(seed) || seed > 9007199254740992.0) {
    return make_error(Status::kInvalidArgument, "--seed: expected a whole number, got '%s'", o.seed.c_str());
  }
  p.seed = static_cast<std::uint64_t>(seed);
  if (!o.camera_noise_px.empty()) {
    ROBOTENIS_ASSIGN_OR_RETURN(p.cameras.sigma_px, config::parse_nonnegative(o.camera_noise_px, "--camera-noise-px"));
    p.scene.camera_sigma_px = p.cameras.sigma_px;  // the estimator assumes the noise there is
  }
  if (!o.camera_latency_ms.empty()) {
    ROBOTENIS_ASSIGN_OR_RETURN(const double ms, config::parse_nonnegative(o.camera_latency_ms, "--camera-latency-ms"));
    p.cameras.latency_s = ms * kMs;
  }
  if (!o.camera_dropout.empty()) {
    ROBOTENIS_ASSIGN_OR_RETURN(p.cameras.dropout, config::parse_in_range(o.camera_dropout, "--camera-dropout", 0, 1));
  }
  if (!o.camera_rate_hz.empty()) {
    ROBOTENIS_ASSIGN_OR_RETURN(p.cameras.rate_hz, config::parse_positive(o.camera_rate_hz, "--camera-rate-hz"));
    p.scene.camera_rate_hz = p.cameras.rate_hz;
  }
  if (!o.spin_y.empty()) {
    ROBOTENIS_TRY(parse_span(o.spin_y, "--spin-y", p.serve.spin_y_min_rev_s, p.serve.spin_y_max_rev_s));
  }
  if (!o.spin_z.empty()) {
    ROBOTENIS_TRY(parse_span(o.spin_z, "--spin-z", p.serve.spin_z_min_rev_s, p.serve.spin_z_max_rev_s));
  }
  if (!o.flight_time.empty()) {
    ROBOTENIS_TRY(parse_span(o.flight_time, "--flight-time", p.serve.flight_time_min_s, p.serve.flight_time_max_s));
  }
  if (!o.aim.empty()) {
    ROBOTENIS_ASSIGN_OR_RETURN(p.scene.aim_T, config::parse_point(o.aim, "--aim"));
  }
  if (!o.ready.empty()) {
    ROBOTENIS_ASSIGN_OR_RETURN(p.ready_m, config::parse_point(o.ready, "--ready"));
  }
  const Result<Vec3> alpha = DeltaKinematics(s.params).inverse_checked(p.ready_m);
  if (!alpha.ok()) return with_context(alpha.error(), "--ready");
  {
    const Result<void> r = p.serve.validate();
    if (!r.ok()) return with_context(r.error(), "the serve distribution");
  }
  {
    const Result<void> r = p.cameras.validate();
    if (!r.ok()) return with_context(r.error(), "the cameras");
  }
  if (o.bus == "can") {
    p.sim.bus = host_sim::SimBus::kCan;
  } else if (o.bus != "direct") {
    return make_error(Status::kInvalidArgument, "--bus: '%s' is not one of direct, can", o.bus.c_str());
  }
  ROBOTENIS_ASSIGN_OR_RETURN(p.sim.plant, parse_plant_options(o.plant, s.params, mujoco_engine_maker()));
  p.sim.controller.gains = controller_config_for(s.params).gains;  // the robot file's [control], then --kd
  if (!o.kd.empty()) {
    ROBOTENIS_ASSIGN_OR_RETURN(p.sim.controller.gains.kd, config::parse_nonnegative(o.kd, "--kd"));
  }
  ROBOTENIS_TRY(check_output_file(o.log, "--log"));
  ROBOTENIS_TRY(check_output_file(o.json, "--json"));
  ROBOTENIS_TRY(check_plot_dir(o.plots));  // first: --animate may write into it
  ROBOTENIS_TRY(check_output_file(o.animate, "--animate"));
  return s;
}

Json spread_json(const host_sim::Spread& s) {
  return {
      {"median", s.n > 0 ? Json(s.median) : Json(nullptr)}, {"p95", s.n > 0 ? Json(s.p95) : Json(nullptr)}, {"n", s.n}};
}

Json play_json(const host_sim::PlaySummary& p, const host_sim::PlayOptions& o) {
  const host_sim::SimSummary& s = p.sim;
  std::uint64_t saturated = 0;
  for (std::uint64_t n : s.saturated_ticks) saturated += n;
  Json j{{"serves", p.serves},
         {"reachable", p.reachable},
         {"hits", p.hits},
         {"returns", p.returns},
         {"return_rate", p.return_rate},
         {"misses",
          {{"late", p.late},
           {"missed", p.missed},
           {"net", p.net},
           {"out", p.out},
           {"unreachable", p.unreachable},
           {"rejected", p.rejected}}},
         {"prediction_error_mm", spread_json(p.prediction_error_mm)},
         {"hit_offset_mm", spread_json(p.hit_offset_mm)},
         {"landing_error_mm", spread_json(p.landing_error_mm)},
         {"estimator_us_max", p.estimator_us_max},
         {"planner_us_max", p.planner_us_max},
         {"replan_us_max", s.replan_us_max},
         {"peak_torque_Nm", std::max({s.peak_torque_Nm[0], s.peak_torque_Nm[1], s.peak_torque_Nm[2]})},
         {"saturated_ticks", saturated},
         {"clamped_ticks", s.clamped_ticks[0] + s.clamped_ticks[1] + s.clamped_ticks[2]},
         {"overruns", s.overruns},
         {"limit_touched", s.stop.limit_touched},
         {"realtime_factor", s.realtime_factor},
         {"simulated_s", s.simulated_s},
         {"seed", o.seed},
         {"aim_T", {o.scene.aim_T.x(), o.scene.aim_T.y(), o.scene.aim_T.z()}}};
  Json leads = Json::array();
  for (const host_sim::LeadError& l : p.prediction_error_by_lead) {
    leads.push_back({{"lead_ms", l.lead_ms},
                     {"median_mm", l.error_mm.n > 0 ? Json(l.error_mm.median) : Json(nullptr)},
                     {"p95_mm", l.error_mm.n > 0 ? Json(l.error_mm.p95) : Json(nullptr)},
                     {"n", l.error_mm.n}});
  }
  j["prediction_error_by_lead"] = leads;
  Json serves = Json::array();
  for (const host_sim::ServeResult& r : p.serve_results) {
    serves.push_back(
        {{"serve", r.serve},
         {"reachable", r.reachable},
         {"outcome", r.outcome},
         {"hit_t", r.hit ? Json(r.hit_t_s) : Json(nullptr)},
         {"hit_offset_mm", r.hit ? Json(r.hit_offset_mm) : Json(nullptr)},
         {"landing", r.landed ? Json({r.landing[0], r.landing[1]}) : Json(nullptr)},
         {"landing_error_mm", r.landed ? Json(r.landing_error_mm) : Json(nullptr)},
         {"prediction_error_mm", r.prediction_error_mm >= 0.0 ? Json(r.prediction_error_mm) : Json(nullptr)},
         {"targets_sent", r.targets_sent},
         {"targets_accepted", r.targets_accepted},
         {"targets_rejected", r.targets_rejected}});
  }
  j["serve_results"] = serves;
  const game::PlayerCounters& c = p.player;
  j["player"] = {{"detections", c.detections},
                 {"detections_refused", c.detections_refused},
                 {"plans", c.plans},
                 {"plans_refused", c.plans_refused},
                 {"targets_sent", c.targets_sent},
                 {"targets_dropped", c.targets_dropped},
                 {"serves_tracked", c.serves}};
  Json refusals = Json::object();
  for (std::size_t i = 1; i < game::kHitRefusals; ++i) {
    refusals[game::to_string(static_cast<game::HitRefusal>(i))] = c.refusals[i];
  }
  j["player"]["plans_refused_by_reason"] = refusals;
  j["player"]["detections_dropped"] = p.detections_dropped;
  Json rejected = Json::object();
  for (std::size_t i = 1; i < p.target_rejections.size(); ++i) {
    if (p.target_rejections[i] > 0) rejected[to_string(static_cast<TargetRejection>(i))] = p.target_rejections[i];
  }
  j["targets_rejected_by_reason"] = rejected;
  return j;
}

void print_play(const host_sim::PlaySummary& p) {
  const host_sim::SimSummary& s = p.sim;
  std::printf("robotenis play: %d serves, %d reachable, %d hit, %d returned: return rate %.1f %%\n", p.serves,
              p.reachable, p.hits, p.returns, 100.0 * p.return_rate);
  std::printf("  misses: %d late, %d missed, %d net, %d out, %d unreachable, %d rejected\n", p.late, p.missed, p.net,
              p.out, p.unreachable, p.rejected);
  auto show = [](const char* name, const host_sim::Spread& x) {
    if (x.n == 0) {
      std::printf("  %s: none\n", name);
    } else {
      std::printf("  %s: median %.1f mm, p95 %.1f mm (%zu)\n", name, x.median, x.p95, x.n);
    }
  };
  show("prediction error 100 ms before the hit", p.prediction_error_mm);
  show("hit offset on the paddle", p.hit_offset_mm);
  show("landing error from the aim point", p.landing_error_mm);
  std::printf("  estimator at most %.1f us a tick, hit planner %.1f us, target planning %.1f us\n", p.estimator_us_max,
              p.planner_us_max, s.replan_us_max);
  std::printf("  peak torque %.1f N m; saturated ticks %llu; overruns %llu; limit touched: %s\n",
              std::max({s.peak_torque_Nm[0], s.peak_torque_Nm[1], s.peak_torque_Nm[2]}),
              static_cast<unsigned long long>(s.saturated_ticks[0]) + s.saturated_ticks[1] + s.saturated_ticks[2],
              static_cast<unsigned long long>(s.overruns), s.stop.limit_touched ? "yes" : "no");
  if (s.stop.limit_touched) {
    std::printf("  largest excursion: %.1f mm outside the workspace, %.2f deg beyond the joint limits\n",
                s.stop.workspace_excursion_mm, s.stop.joint_excursion_rad / kDegToRad);
  }
  std::printf("  %.1f s simulated in %.2f s: %.0fx real time\n", s.simulated_s, s.wall_s, s.realtime_factor);
}

Result<int> run_play(const PlayCliOptions& o) {
  ROBOTENIS_ASSIGN_OR_RETURN(PlaySetup s, setup(o));
  static const platform::MonotonicClock wall_clock;
  s.options.sim.wall_clock = &wall_clock;
  const bool pictures = !o.plots.empty() || !o.animate.empty();
  const bool want_log = !o.log.empty() || pictures;
  std::vector<host_sim::PlayLogRow> log;
  host_sim::PlaySummary p;
  const Result<void> r = host_sim::run_play(s.params, s.options, p, want_log ? &log : nullptr);
  if (!r.ok()) return with_context(r.error(), "play refused");
  print_play(p);
  // Fewer serves than asked: the robot never got (back) to the ready point; say why, and fail.
  const bool short_of_serves = p.serves < s.options.serves;
  if (short_of_serves) {
    std::printf("robotenis play: %d of %d serves played: %s%s%s\n", p.serves, s.options.serves,
                p.sim.stop.outcome.c_str(), p.sim.stop.why.empty() ? "" : ": ", p.sim.stop.why.c_str());
  }
  const Json j = play_json(p, s.options);
  const std::string json_path = !o.json.empty() ? o.json : (o.plots.empty() ? "" : o.plots + "/summary.json");
  if (!json_path.empty()) {
    ROBOTENIS_TRY(write_json(json_path, j));
  }
  const std::string log_path =
      !o.log.empty() ? o.log : (pictures ? (o.plots.empty() ? o.animate + ".csv" : o.plots + "/play.csv") : "");
  if (!log_path.empty()) {
    ROBOTENIS_TRY(host_sim::write_play_log_csv(log_path, log));
  }
  if (pictures) {
    std::string summary_path = json_path;
    if (summary_path.empty()) {
      summary_path = o.animate + ".json";
      ROBOTENIS_TRY(write_json(summary_path, j));
    }
    std::vector<std::string> args{log_path, summary_path};
    if (!o.plots.empty()) {
      args.emplace_back("--plots");
      args.push_back(o.plots);
    }
    if (!o.animate.empty()) {
      args.emplace_back("--animate");
      args.push_back(o.animate);
    }
    ROBOTENIS_TRY(run_plotter("plot_play.py", args));
  }
  if (short_of_serves) return std::max(kExitStopped, exit_status(p.sim.stop));
  return 0;
}

}  // namespace

void add_play_command(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<PlayCliOptions>();
  CLI::App* c = app.add_subcommand(
      "play", "Play table tennis in the simulation: serves, cameras, the ball estimator and the hit planner");
  c->add_option("--serves", o->serves, "how many serves, back to back (default 10)");
  c->add_option("--seed", o->seed, "the seed of the serves and the camera noise (default 1)");
  c->add_option("--robot", o->robot, "the robot file (default: the reference robot)");
  c->add_option("--scene", o->scene, "the scene file (default: SPEC section 10; tools/data/scene.toml lists it)");
  c->add_option("--json", o->json, "write the results as JSON");
  c->add_option("--log", o->log, "write the play log (CSV, a row a tick, the table frame)");
  c->add_option("--plots", o->plots, "write a picture of each serve and the statistics into this folder");
  c->add_option("--animate", o->animate, "write an animation of the first serves (GIF)");
  c->add_option("--camera-noise-px", o->camera_noise_px, "the detections' noise sigma [px] (default 0.5)");
  c->add_option("--camera-latency-ms", o->camera_latency_ms, "from the exposure to the delivery [ms] (default 8)");
  c->add_option("--camera-dropout", o->camera_dropout, "the probability a camera misses the ball (default 0.02)");
  c->add_option("--camera-rate-hz", o->camera_rate_hz, "the cameras' frame rate [Hz] (default 200)");
  c->add_option("--spin-y", o->spin_y, "the serves' top/back spin range LO,HI [rev/s] (default -30,30)");
  c->add_option("--spin-z", o->spin_z, "the serves' side spin range LO,HI [rev/s] (default -10,10)");
  c->add_option("--flight-time", o->flight_time,
                "the serves' flight time to their bounce LO,HI [s] (their speed; default 0.35,0.55)");
  c->add_option("--aim", o->aim, "where returns are aimed X,Y,Z in the table frame [m] (default 0.685,0,0)");
  c->add_option("--ready", o->ready, "the robot's ready point X,Y,Z in its base frame [m] (default 0,0,0.75)");
  c->add_option("--bus", o->bus, "direct (in-process drives) or can (the CANopen stack on a simulated bus)");
  c->add_option("--kd", o->kd,
                "the controller's velocity-error gain Kd [-] (default: the robot file's control.kd, 2 if not given; 1 "
                "against an elastic gear)");
  add_plant_options(c, o->plant);
  c->footer(
      "Exit status: 0 every serve was played; 3 (a controlled stop) or 4 (uncontrolled) when fewer were, the robot\n"
      "not getting (back) to the ready point; 2 a bad option or file.");
  commands.push_back({c, [o] { return run_play(*o); }});
}

}  // namespace robotenis::tools
