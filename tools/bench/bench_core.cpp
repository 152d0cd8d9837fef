// Timings of the control core. Each operation is timed call by call over many
// iterations (after a warm-up), the clock's own cost subtracted; the median and
// the worst call are reported. Writes a JSON list of {name, median_ns, max_ns}.
//
//   robotenis_bench [--json FILE] [--iterations N]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "config/motion_file.hpp"
#include "control/control_law.hpp"
#include "controller/controller.hpp"
#include "drivers/can/can_wire.hpp"
#include "drivers/canopen/codec.hpp"
#include "dynamics/inverse_dynamics.hpp"
#include "game/ball_estimator.hpp"
#include "game/hit_planner.hpp"
#include "host_sim/game.hpp"
#include "host_sim/plant.hpp"
#include "host_sim/simulation.hpp"
#include "host_sim/world/cameras.hpp"
#include "host_sim/world/serve.hpp"
#include "kinematics/kinematics.hpp"
#include "planning/target_planner.hpp"
#include "platform/linux/monotonic_clock.hpp"
#include "scheduler/clock.hpp"
#include "system/controller_stack.hpp"
#include "tools/cli/cli_main.hpp"
#include "trajectory/trajectory.hpp"

#ifdef ROBOTENIS_HAVE_MUJOCO
#include <mujoco/mujoco.h>

#include "host_sim/mujoco/mujoco_robot.hpp"
#endif

using namespace robotenis;
using BenchClock = std::chrono::steady_clock;

namespace {

// Keeps the optimiser from dropping a result.
template <typename T>
void keep(const T& value) {
  asm volatile("" : : "g"(&value) : "memory");
}

struct Figure {
  std::string name;
  double median_ns;
  double max_ns;
  double p99_ns;
};

double clock_overhead_ns() {
  std::vector<double> t(20000);
  for (double& x : t) {
    const auto a = BenchClock::now();
    const auto b = BenchClock::now();
    x = std::chrono::duration<double, std::nano>(b - a).count();
  }
  std::nth_element(t.begin(), t.begin() + static_cast<long>(t.size() / 2), t.end());
  return t[t.size() / 2];
}

Figure time_it(const std::string& name, long iterations, double overhead_ns, const std::function<void(long)>& op) {
  for (long i = 0; i < iterations / 10; ++i) op(i);  // warm-up
  std::vector<double> t(static_cast<std::size_t>(iterations));
  for (long i = 0; i < iterations; ++i) {
    const auto a = BenchClock::now();
    op(i);
    const auto b = BenchClock::now();
    t[static_cast<std::size_t>(i)] =
        std::max(0.0, std::chrono::duration<double, std::nano>(b - a).count() - overhead_ns);
  }
  std::sort(t.begin(), t.end());
  return {name, t[t.size() / 2], t.back(), t[t.size() * 99 / 100]};
}

struct BenchArgs {
  std::string json_path;
  long iterations = 200000;
};

Result<BenchArgs> parse_args(int argc, char** argv) {
  BenchArgs args;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--json") == 0 && i + 1 < argc) {
      args.json_path = argv[++i];
    } else if (std::strcmp(argv[i], "--iterations") == 0 && i + 1 < argc) {
      args.iterations = std::strtol(argv[++i], nullptr, 10);
      if (args.iterations < 100) return make_error(Status::kInvalidArgument, "--iterations must be >= 100");
    } else {
      return make_error(Status::kInvalidArgument, "unknown argument '%s' (use --json FILE, --iterations N)", argv[i]);
    }
  }
  return args;
}

const Vec3 kBenchWaypoints[] = {
    {0.0, 0.0, 0.75}, {0.269, -0.261, 0.659}, {-0.035, -0.065, 0.656}, {0.261, 0.192, 0.728}};
constexpr double kBenchSpeed_m_s = 4.0;
constexpr double kBenchAccel_m_s2 = 98.1;

/// The benchmark motion sampled every 1 ms, with each sample's joint motion and pose terms:
/// the inputs of the timed operations, computed beforehand.
struct BenchSamples {
  Motion* motion = nullptr;
  std::vector<CartesianSample> cart;
  std::vector<Vec3> alphas;
  std::vector<JointMotion> joints;
  std::vector<PoseTerms> terms;
  std::size_t mask = 0;  // size - 1 (a power of two)
  double t_of(long i) const { return std::fmod(static_cast<double>(i) * 1e-3, motion->duration_s()); }
};

Result<BenchSamples> bench_samples(const DeltaKinematics& kin) {
  static Motion motion;
  if (!motion.build(kBenchWaypoints, 4, kBenchSpeed_m_s, kBenchAccel_m_s2).ok()) {
    return make_error(Status::kInvalidArgument, "benchmark motion rejected");
  }
  BenchSamples b;
  b.motion = &motion;
  constexpr std::size_t kSamples = 4096;
  b.cart.resize(kSamples);
  b.alphas.resize(kSamples);
  b.joints.resize(kSamples);
  b.terms.resize(kSamples);
  b.mask = kSamples - 1;
  for (std::size_t k = 0; k < kSamples; ++k) {
    b.cart[k] = motion.eval(b.t_of(static_cast<long>(k)));
    b.alphas[k] = *kin.inverse(b.cart[k].p_m);
    b.joints[k] = *kin.inverse_motion(b.cart[k].p_m, b.cart[k].v_m_s, b.cart[k].a_m_s2);
    b.terms[k] = kin.pose_terms(b.cart[k].p_m, b.alphas[k]);
  }
  return b;
}

/// The core's operations one by one, each on precomputed inputs so that a
/// figure times only its own operation.
Result<void> core_figures(const RobotParams& params, long iterations, double overhead, std::vector<Figure>& figures) {
  const DeltaKinematics kin(params);
  const InverseDynamics dyn(params, DynamicsModel::kFull);
  const Result<ControlLaw> law = ControlLaw::make(ControlGains{ControlForm::kFfpdVel}, params.drive);
  if (!law.ok()) return law.error();
  ROBOTENIS_ASSIGN_OR_RETURN(const BenchSamples b, bench_samples(kin));
  const Motion& motion = *b.motion;
  auto t_of = [&b](long i) { return b.t_of(i); };
  const std::vector<CartesianSample>& samples = b.cart;
  const std::vector<Vec3>& alphas = b.alphas;
  const std::vector<JointMotion>& joints = b.joints;
  const std::vector<PoseTerms>& terms = b.terms;
  const std::size_t mask = b.mask;
  figures.push_back(time_it("inverse_kinematics", iterations, overhead,
                            [&](long i) { keep(kin.inverse(samples[static_cast<std::size_t>(i) & mask].p_m)); }));
  figures.push_back(time_it("forward_kinematics", iterations, overhead,
                            [&](long i) { keep(kin.forward(alphas[static_cast<std::size_t>(i) & mask])); }));
  figures.push_back(time_it("inverse_dynamics_full", iterations, overhead, [&](long i) {
    const std::size_t k = static_cast<std::size_t>(i) & mask;
    keep(dyn.compute(terms[k], joints[k], samples[k].v_m_s, samples[k].a_m_s2));
  }));
  figures.push_back(time_it("joint_motion", iterations, overhead, [&](long i) {
    const CartesianSample& s = samples[static_cast<std::size_t>(i) & mask];
    keep(kin.inverse_motion(s.p_m, s.v_m_s, s.a_m_s2));
  }));
  figures.push_back(time_it("trajectory_eval", iterations, overhead, [&](long i) { keep(motion.eval(t_of(i))); }));
  figures.push_back(time_it("control_step", iterations, overhead, [&](long i) {
    // The whole per-tick computation of the controller: trajectory, inverse
    // kinematics with rates, inverse dynamics, control law.
    const CartesianSample s = motion.eval(t_of(i));
    const Result<JointMotion> j = kin.inverse_motion(s.p_m, s.v_m_s, s.a_m_s2);
    const Result<DynamicsResult> d = dyn.compute(kin.pose_terms(s.p_m, j->alpha_rad), *j, s.v_m_s, s.a_m_s2);
    ControlInput in;
    in.alpha_d_rad = j->alpha_rad;
    in.alpha_dot_d_rad_s = j->alpha_dot_rad_s;
    in.alpha_dot_ff_rad_s = j->alpha_dot_rad_s;
    in.tau_d_Nm = d->tau_Nm;
    in.alpha_rad = alphas[static_cast<std::size_t>(i) & mask];
    in.alpha_dot_rad_s = j->alpha_dot_rad_s;
    keep(law->update(in));
  }));
  return {};
}

/// The bus-load count of one frame (the master counts every frame of every cycle): the packed
/// count the code uses, and the bit-per-byte reference it is tested against, on a cycle's frames.
void can_figures(long iterations, double overhead, std::vector<Figure>& figures) {
  std::vector<can::Frame> frames;
  for (std::uint8_t node = 1; node <= 3; ++node) {
    for (int k = 0; k < 64; ++k) {
      canopen::Rpdo1 r;
      r.controlword = 0x0F;
      r.target_velocity_counts_s = 1000 * k - 30000 * node;
      frames.push_back(canopen::encode_rpdo1(node, r));
      canopen::Tpdo1 t;
      t.statusword = 0x37;
      t.position_counts = 4096 * k + 77 * node;
      frames.push_back(canopen::encode_tpdo1(node, t));
    }
  }
  frames.push_back(canopen::encode_sync());
  const std::size_t n = frames.size();
  figures.push_back(time_it("can_frame_bits", iterations, overhead,
                            [&](long i) { keep(can::frame_bits_on_wire(frames[static_cast<std::size_t>(i) % n])); }));
  figures.push_back(time_it("can_frame_bits_reference", iterations, overhead, [&](long i) {
    keep(can::wire::stuff(can::wire::region_bits(frames[static_cast<std::size_t>(i) % n])).size);
  }));
}

/// The plant's step (1 ms of simulated time: 10 RK4 substeps), holding still at the workspace centre.
Result<void> plant_figure(const RobotParams& params, long iterations, double overhead, std::vector<Figure>& figures) {
  host_sim::Plant plant;
  ROBOTENIS_TRY(plant.configure(params, host_sim::PlantOptions{}));
  host_sim::DriveInput hold;
  hold.enabled = {true, true, true};
  (void)plant.set_drive_input(hold);
  figures.push_back(time_it("plant_tick", iterations, overhead, [&plant](long) { plant.tick(); }));
  return {};
}

#ifdef ROBOTENIS_HAVE_MUJOCO
/// The performance peer: MuJoCo on the same robot (the MJCF of host_sim/mujoco). Its inverse
/// dynamics of the closed-loop state beside the project's `full` model, and its step (1 ms,
/// the model's Euler step with the loop constraints) beside the plant's.
Result<void> mujoco_figures(const RobotParams& params, long iterations, double overhead, std::vector<Figure>& figures) {
  ROBOTENIS_ASSIGN_OR_RETURN(std::unique_ptr<mujoco::MujocoRobot> robot, mujoco::MujocoRobot::load(params));
  const DeltaKinematics kin(params);
  ROBOTENIS_ASSIGN_OR_RETURN(const BenchSamples b, bench_samples(kin));
  figures.push_back(time_it("mujoco_inverse", iterations, overhead, [&](long i) {
    const std::size_t k = static_cast<std::size_t>(i) & b.mask;
    robot->set_state(b.cart[k].p_m, b.cart[k].v_m_s, b.cart[k].a_m_s2, b.joints[k]);
    keep(robot->inverse().tau_Nm);
  }));
  const mjModel* m = robot->model();
  mjData* d = robot->data();
  robot->set_state(b.cart[0].p_m, b.cart[0].v_m_s, b.cart[0].a_m_s2, b.joints[0]);
  figures.push_back(time_it("mj_inverse", iterations, overhead, [&](long) { mj_inverse(m, d); }));
  // From rest at a pose of the motion, again every 100 steps (the arms are free: they fall).
  const std::vector<double> pose(d->qpos, d->qpos + m->nq);
  constexpr long kRestart = 100;
  figures.push_back(time_it("mj_step", iterations, overhead, [&](long i) {
    if (i % kRestart == 0) {
      mju_copy(d->qpos, pose.data(), m->nq);
      mju_zero(d->qvel, m->nv);
      mju_zero(d->qacc, m->nv);
    }
    mj_step(m, d);
  }));
  return {};
}
#endif

/// Ideal drives for the controller's tick: they integrate the command.
struct IdealDrives final : DrivePort {
  Vec3 alpha = Vec3::Zero();
  Vec3 due = Vec3::Zero();
  bool enabled = false;
  Status DoRead(std::uint64_t, DriveFeedback& out) override {
    for (int i = 0; i < 3; ++i) out.axis[static_cast<std::size_t>(i)] = {alpha[i], true, enabled, DriveFault::kNone, 0};
    return Status::kOk;
  }
  Status DoWrite(std::uint64_t, const DriveCommand& c) override {
    alpha += (enabled ? 1e-3 : 0.0) * due;
    due = Vec3(c.velocity_rad_s[0], c.velocity_rad_s[1], c.velocity_rad_s[2]);
    enabled = c.enable;
    return Status::kOk;
  }
};

/// One whole tick of the Controller through the Scheduler (all seven tasks,
/// two inverse kinematics with rates a tick: now and at the feed-forward
/// instant), against ideal drives.
Result<void> controller_tick_figure(const RobotParams& params, long iterations, double overhead,
                                    std::vector<Figure>& figures) {
  const DeltaKinematics kin(params);
  static Motion long_motion;
  std::vector<Vec3> loop;
  for (int r = 0; r < 60; ++r) {
    for (const Vec3& w : kBenchWaypoints) loop.push_back(w);
  }
  loop.push_back(kBenchWaypoints[0]);
  ROBOTENIS_TRY(long_motion.build(loop.data(), static_cast<int>(loop.size()), kBenchSpeed_m_s, kBenchAccel_m_s2));
  auto drives = std::make_unique<IdealDrives>();
  drives->alpha = *kin.inverse(kBenchWaypoints[0]);
  ControllerConfig cfg;
  cfg.gains.kd = 0.0;  // ideal drives have no velocity loop to damp
  SimulatedClock sim_clock;
  auto stack = std::make_unique<ControllerStack>();
  TelemetryRecord rec;
  if (!stack->assemble(params, cfg, *drives, sim_clock).ok() || !stack->load_motion(long_motion).ok() ||
      !stack->start().ok()) {
    return make_error(Status::kNotReady, "controller set-up failed");
  }
  Controller& ctl = stack->controller();
  for (int k = 0; k < 200; ++k) {  // enable and settle before timing
    (void)stack->tick();
    while (ctl.telemetry_buffer().pop(rec)) {
    }
  }
  const long ticks = std::min<long>(iterations, static_cast<long>(long_motion.duration_s() * 900.0));
  figures.push_back(time_it("controller_tick", ticks, overhead, [&](long) {
    (void)stack->tick();
    (void)ctl.telemetry_buffer().pop(rec);
  }));
  if (ctl.state() != ControllerState::kRunning) {
    return make_error(Status::kNotReady, "the controller left the motion (%s)", to_string(ctl.state()));
  }
  return {};
}

/// Planning and validating one run-time target (TargetPlanner::plan: the way
/// there from the desired state, the search for the shortest way back, the
/// limits along the curve, validate_path with the torque check). Targets of
/// the table-tennis scene, each decided 120 ms after the one before, so that
/// the plan starts from rest, mid-flight or on the way back in turn.
Result<void> target_figure(const RobotParams& params, double overhead, std::vector<Figure>& figures) {
  constexpr long kTargetCalls = 5000;
  constexpr std::uint64_t kTicksBetween = 120;
  struct Hit {
    Vec3 p, v;
  };
  const Hit hits[] = {{{0.12, -0.08, 0.71}, {1.5, 0.0, -0.3}}, {{-0.15, 0.15, 0.80}, {1.8, 0.2, -0.4}},
                      {{0.22, 0.06, 0.68}, {2.0, -0.3, -0.5}}, {{-0.20, -0.20, 0.65}, {1.2, 0.3, -0.2}},
                      {{0.05, 0.20, 0.76}, {1.0, 0.0, 0.0}},   {{0.0, 0.0, 0.75}, {2.5, 0.0, -0.5}}};
  constexpr long kHits = static_cast<long>(sizeof hits / sizeof hits[0]);
  TargetPlanner planner(params, TargetPlannerConfig{});
  planner.begin(Vec3(0.0, 0.0, 0.75), 0);
  std::uint64_t tick = 0;
  long accepted = 0;
  long calls = 0;
  figures.push_back(time_it("target_plan", kTargetCalls, overhead, [&](long i) {
    const Hit& h = hits[i % kHits];
    TargetRequest r;
    r.id = static_cast<std::uint32_t>(i);
    r.p_m = h.p;
    r.v_m_s = h.v;
    r.t_arrive_s = planner.motion_time_s(tick) + 0.25 + 0.05 * static_cast<double>(i % 3);
    accepted += planner.plan(r, tick) == TargetRejection::kNone ? 1 : 0;
    ++calls;
    tick += kTicksBetween;
  }));
  std::printf("target_plan: %ld of %ld targets accepted (the rest rejected by the limits along the way)\n", accepted,
              calls);
  if (accepted * 2 < calls) return make_error(Status::kNotReady, "most bench targets were rejected");
  return {};
}

/// The game's firmware side on the serves of the default scene: the ball
/// estimator's update (one stereo detection each, exact projections) and the
/// hit planner's plan on each new estimate (warm, as the player calls it),
/// over whole serves from the launch to the bounce and on to the hit.
Result<void> game_figures(const RobotParams& params, double overhead, std::vector<Figure>& figures) {
  constexpr int kServes = 20;
  constexpr double kFrame_s = 0.005;
  constexpr int kFrames = 130;  // 0.65 s: the launch, the bounce, the reach
  const game::GameScene scene;
  ROBOTENIS_ASSIGN_OR_RETURN(host_sim::Launcher launcher, host_sim::Launcher::make(scene, host_sim::ServeParams{}, 1));
  ROBOTENIS_ASSIGN_OR_RETURN(const game::Camera left, game::Camera::make(scene.cameras[0]));
  ROBOTENIS_ASSIGN_OR_RETURN(const game::Camera right, game::Camera::make(scene.cameras[1]));
  std::vector<game::Detection> detections;
  for (int s = 0; s < kServes; ++s) {
    ROBOTENIS_ASSIGN_OR_RETURN(const host_sim::Serve serve, launcher.draw());
    for (int k = 0; k < kFrames; ++k) {
      const double t = k * kFrame_s;
      const game::BallState b = game::fly_over_table(scene, serve.initial, t, 2.5e-4);
      game::Detection d;
      d.frame = static_cast<std::uint32_t>(s * kFrames + k);
      d.t_exposure_s = 10.0 * s + t;
      const Result<game::Pixel> a = left.project(b.p);
      const Result<game::Pixel> c = right.project(b.p);
      d.seen = {a.ok(), c.ok()};
      if (a.ok()) d.px[0] = *a;
      if (c.ok()) d.px[1] = *c;
      detections.push_back(d);
    }
  }
  game::BallEstimator estimator;
  ROBOTENIS_TRY(estimator.configure(scene, game::BallEstimatorConfig{}));
  game::HitPlanner planner;
  const Vec3 lo(params.limits.workspace_min_m[0], params.limits.workspace_min_m[1], params.limits.workspace_min_m[2]);
  const Vec3 hi(params.limits.workspace_max_m[0], params.limits.workspace_max_m[1], params.limits.workspace_max_m[2]);
  ROBOTENIS_TRY(planner.configure(scene, lo, hi, game::HitPlannerConfig{}));
  const long n = static_cast<long>(detections.size());
  figures.push_back(time_it("ball_estimator_update", n, overhead, [&](long i) {
    const game::Detection& d = detections[static_cast<std::size_t>(i % n)];
    if (d.frame % kFrames == 0) estimator.reset();
    keep(estimator.update(d));
  }));
  // The plans on the estimates of a second pass (the estimator's states as the player sees them).
  std::vector<std::pair<game::BallState, double>> states;
  estimator.reset();
  for (const game::Detection& d : detections) {
    if (d.frame % kFrames == 0) estimator.reset();
    (void)estimator.update(d);
    if (estimator.tracking() && estimator.state().v.x() < 0.0)
      states.emplace_back(estimator.state(), estimator.time_s());
  }
  long planned = 0;
  const long m = static_cast<long>(states.size());
  figures.push_back(time_it("hit_plan", m, overhead, [&](long i) {
    const auto& [b, t] = states[static_cast<std::size_t>(i % m)];
    planned += planner.plan(b, t).ok() ? 1 : 0;
  }));
  std::printf("hit_plan: %ld of %ld estimates planned (the others: no reachable point yet, or before the bounce)\n",
              planned, m + m / 10);
  return {};
}

/// robotenis play's default scene, whole: the world, the cameras, the player
/// and the controller against the plant. Returns the real-time factor.
Result<double> play_figure(const RobotParams& params) {
  const platform::MonotonicClock wall_clock;
  host_sim::PlayOptions o;
  o.serves = 20;
  o.record_log = false;
  o.sim.wall_clock = &wall_clock;
  host_sim::PlaySummary p;
  ROBOTENIS_TRY(host_sim::run_play(params, o, p, nullptr));
  std::printf("play: %d serves, %d returned, %.1f s simulated: %.0fx faster than real time\n", p.serves, p.returns,
              p.sim.simulated_s, p.sim.realtime_factor);
  return p.sim.realtime_factor;
}

/// The whole host-in-the-loop run of the table-tennis motion, several times:
/// controller, scheduler and plant (10 RK4 substeps a tick) in lock step.
/// Returns the real-time factors of the runs, sorted.
Result<std::vector<double>> sim_figures(const RobotParams& params, int runs, std::vector<Figure>& figures) {
  static Motion tabletennis;
  const Result<std::vector<Vec3>> tt = config::load_waypoints("");
  if (!tt.ok() ||
      !tabletennis.build(tt->data(), static_cast<int>(tt->size()), kBenchSpeed_m_s, kBenchAccel_m_s2).ok()) {
    return make_error(Status::kInvalidArgument, "the table-tennis motion was refused");
  }
  const platform::MonotonicClock wall_clock;
  std::vector<double> run_ns, tick_ns, factor;
  for (int r = 0; r < runs; ++r) {
    host_sim::SimSummary sum;
    host_sim::SimOptions opt;
    opt.record_log = false;
    opt.wall_clock = &wall_clock;
    if (!host_sim::run_simulation(params, tabletennis, opt, sum, nullptr).ok() || !sum.completed) {
      return make_error(Status::kNotReady, "the simulation did not complete");
    }
    run_ns.push_back(sum.wall_s * 1e9);
    tick_ns.push_back(sum.wall_s * 1e9 / static_cast<double>(sum.ticks));
    factor.push_back(sum.realtime_factor);
  }
  std::sort(run_ns.begin(), run_ns.end());
  std::sort(tick_ns.begin(), tick_ns.end());
  std::sort(factor.begin(), factor.end());
  figures.push_back({"sim_tick", tick_ns[tick_ns.size() / 2], tick_ns.back(), tick_ns.back()});
  figures.push_back({"sim_tabletennis_run", run_ns[run_ns.size() / 2], run_ns.back(), run_ns.back()});
  return factor;
}

/// MuJoCo against the project, when both were timed: the ratios of the medians.
void print_peer_ratios(const std::vector<Figure>& figures) {
  auto median = [&figures](const char* name) {
    for (const Figure& f : figures) {
      if (f.name == name) return f.median_ns;
    }
    return -1.0;
  };
  const double ours_id = median("inverse_dynamics_full"), theirs_id = median("mujoco_inverse");
  const double raw_id = median("mj_inverse"), ours_step = median("plant_tick"), theirs_step = median("mj_step");
  if (theirs_id < 0.0 || ours_id <= 0.0 || ours_step <= 0.0) return;
  std::printf(
      "MuJoCo peer: inverse dynamics of a closed-loop state %.0fx the project's (mj_inverse alone %.0fx); "
      "a 1 ms step %.2fx the plant's (MuJoCo: one Euler step; the plant: 10 RK4 substeps)\n",
      theirs_id / ours_id, raw_id / ours_id, theirs_step / ours_step);
}

Result<void> write_json(const std::string& path, const std::vector<Figure>& figures, const std::vector<double>& factor,
                        double play_factor) {
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const Figure& f : figures) {
    nlohmann::ordered_json j{{"name", f.name}, {"median_ns", f.median_ns}, {"p99_ns", f.p99_ns}, {"max_ns", f.max_ns}};
    if (f.name == "sim_tabletennis_run") {
      j["realtime_factor_median"] = factor[factor.size() / 2];
      j["realtime_factor_min"] = factor.front();
    }
    list.push_back(j);
  }
  list.push_back({{"name", "play_20_serves"}, {"realtime_factor", play_factor}});
  std::ofstream out(path);
  out << list.dump(2) << "\n";
  if (!out) return make_error(Status::kIoError, "cannot write '%s'", path.c_str());
  std::printf("wrote %s\n", path.c_str());
  return {};
}

Result<int> run(const BenchArgs& args) {
  const RobotParams params;
  const double overhead = clock_overhead_ns();
  std::vector<Figure> figures;
  constexpr int kSimRuns = 15;
  ROBOTENIS_TRY(core_figures(params, args.iterations, overhead, figures));
  can_figures(args.iterations, overhead, figures);
  ROBOTENIS_TRY(plant_figure(params, args.iterations, overhead, figures));
#ifdef ROBOTENIS_HAVE_MUJOCO
  ROBOTENIS_TRY(mujoco_figures(params, args.iterations, overhead, figures));
#endif
  ROBOTENIS_TRY(controller_tick_figure(params, args.iterations, overhead, figures));
  ROBOTENIS_TRY(target_figure(params, overhead, figures));
  ROBOTENIS_TRY(game_figures(params, overhead, figures));
  std::vector<double> factor;
  ROBOTENIS_ASSIGN_OR_RETURN(factor, sim_figures(params, kSimRuns, figures));
  std::printf("%-24s %12s %12s %12s\n", "operation", "median [ns]", "p99 [ns]", "max [ns]");
  for (const Figure& f : figures) {
    std::printf("%-24s %12.0f %12.0f %12.0f\n", f.name.c_str(), f.median_ns, f.p99_ns, f.max_ns);
  }
  std::printf(
      "(%ld timed calls each; clock overhead %.0f ns subtracted; sim figures over %d whole runs,\n"
      " sim_tick = one 1 ms tick of controller + plant, averaged over a run)\n",
      args.iterations, overhead, kSimRuns);
  std::printf("simulation: %.0fx faster than real time (median of %d runs, worst %.0fx)\n", factor[factor.size() / 2],
              kSimRuns, factor.front());
  print_peer_ratios(figures);
  ROBOTENIS_ASSIGN_OR_RETURN(const double play_factor, play_figure(params));
  if (!args.json_path.empty()) ROBOTENIS_TRY(write_json(args.json_path, figures, factor, play_factor));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return robotenis::tools::guarded_main("robotenis_bench", [&] {
    const Result<BenchArgs> args = parse_args(argc, argv);
    if (!args.ok()) {
      robotenis::tools::print_error("robotenis_bench", args.error());
      return robotenis::tools::kExitBadInput;
    }
    const Result<int> status = run(*args);
    if (!status.ok()) {
      robotenis::tools::print_error("robotenis_bench", status.error());
      return robotenis::tools::kExitFailure;
    }
    return *status;
  });
}
