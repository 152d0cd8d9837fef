// The game on the board's interfaces (tools/fw/board_player.*, robotenis-fw
// --play): the controller stack in the target mode on the in-memory CAN bus
// with three simulated CiA 402 drives and the plant, the player configured by
// BoardPlayer and fed only by its UDP receiver. The test is the vision
// computer and the world: the serves' true flight (the paddle where the
// simulated platform is), the two cameras, and each detection encoded as the
// protocol's detection message and sent over loopback UDP, stamped on the
// motion clock. In lock step: each tick, the detections delivered by then are
// sent and the test waits until the receiver has put them into the player's
// inbox, then the controller ticks. Checked on the world's truth: every serve
// is returned onto the opponent's half; every detection was answered accepted.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "comm/target_protocol.hpp"
#include "host_sim/drive_side.hpp"
#include "host_sim/world/ball_world.hpp"
#include "host_sim/world/cameras.hpp"
#include "host_sim/world/serve.hpp"
#include "support/tick_clock.hpp"
#include "system/controller_stack.hpp"
#include "tools/fw/board_player.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;

namespace {

const Vec3 kReady(0.0, 0.0, 0.75);
constexpr double kRestSpeed_mps = 1e-3;
constexpr double kRestDistance_m = 1e-3;

using test::TickClock;

/// The vision computer's socket: sends detections, counts the answers.
class Vision {
 public:
  explicit Vision(int port) : fd_(socket(AF_INET, SOCK_DGRAM, 0)) {
    to_.sin_family = AF_INET;
    to_.sin_port = htons(static_cast<std::uint16_t>(port));
    to_.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~Vision() { close(fd_); }
  Vision(const Vision&) = delete;
  Vision& operator=(const Vision&) = delete;
  void send(const game::Detection& d) {
    comm::DetectionPacket p;
    p.seq = d.frame;
    p.timestamp_us = 1 + static_cast<std::uint64_t>(std::llround(d.t_exposure_s * 1e6));
    p.t_exposure_s = d.t_exposure_s;
    p.seen = d.seen;
    p.px = d.px;
    std::uint8_t b[comm::kDetectionPacketBytes];
    comm::encode_detection(p, b);
    (void)sendto(fd_, b, sizeof b, 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_);
    ++sent;
  }
  void drain() {
    std::uint8_t b[256];
    for (;;) {
      const ssize_t n = recv(fd_, b, sizeof b, MSG_DONTWAIT);
      if (n < 0) return;
      comm::TargetAck a;
      if (comm::decode_ack(b, static_cast<std::size_t>(n), a) != comm::DecodeError::kNone ||
          a.answers != comm::MessageKind::kDetection) {
        ++other;
      } else if (a.verdict == TargetVerdict::kAccepted) {
        ++accepted;
      } else {
        ++refused;
      }
    }
  }
  std::uint64_t sent = 0, accepted = 0, refused = 0, other = 0;

 private:
  int fd_;
  sockaddr_in to_{};
};

struct ServeRecord {
  host_sim::ServeOutcome outcome = host_sim::ServeOutcome::kInPlay;
  double hit_offset_mm = -1.0;
};

}  // namespace

TEST_GROUP(PlayOverUdp){};

TEST(PlayOverUdp, ServesWhoseDetectionsComeOverLoopbackUdpAreReturned) {
  const RobotParams params{};
  const game::GameScene scene{};
  constexpr std::uint64_t kSeed = 7;
  constexpr int kServes = 3;
  auto robot = host_sim::SimulatedRobot::make(params, host_sim::PlantOptions{}, kReady, host_sim::SimBus::kCan);
  CHECK_TEXT(robot.ok(), robot.ok() ? "" : robot.error().context.data());
  TickClock clock;
  auto stack = std::make_unique<ControllerStack>();
  CHECK(stack->assemble(params, ControllerConfig{}, (*robot)->port(), clock).ok());
  auto board = tools::BoardPlayer::open(scene, params, game::PlayerConfig{}, *stack, "127.0.0.1", 0);
  CHECK_TEXT(board.ok(), board.ok() ? "" : board.error().context.data());
  CHECK(stack->start_targets(kReady).ok());
  tools::TargetLink& link = (*board)->link();
  Vision vision(link.port());

  auto launcher = host_sim::Launcher::make(scene, host_sim::ServeParams{}, kSeed);
  auto world = host_sim::BallWorld::make(scene, host_sim::BallWorldParams{});
  auto cameras = host_sim::CameraSim::make(scene, host_sim::CameraSimParams::from_scene(scene), kSeed);
  CHECK(launcher.ok() && world.ok() && cameras.ok());

  Controller& c = stack->controller();
  host_sim::Plant& plant = (*robot)->plant();
  std::vector<ServeRecord> served;
  bool serving = false, world_started = false;
  double rest_since = -1.0, decided_at = -1.0, serve_t0 = 0.0;
  Vec3 last_paddle = Vec3::Zero(), last_paddle_v = Vec3::Zero();
  const std::uint64_t max_ticks = 30000;  // 30 s of motion: far more than three serves need
  std::uint64_t tick = 0;
  for (; tick < max_ticks && static_cast<int>(served.size()) < kServes; ++tick) {
    clock.set(tick * stack->period_ns());
    const bool ready = c.mode() == SequencerMode::kMotion && c.signals().plan.path != nullptr;
    if (ready) {
      const double t = c.motion_time_s();
      const host_sim::PlantTruth& truth = plant.truth();
      const Vec3 paddle = scene.frames.point_to_table(truth.p_m + scene.paddle.offset_B);
      const Vec3 paddle_v = game::FrameParams::vector_to_table(truth.v_mps);
      if (world_started) {
        CHECK(host_sim::step_with_cameras(*world, *cameras, t, last_paddle, last_paddle_v).ok());
      }
      world_started = true;
      last_paddle = paddle;
      last_paddle_v = paddle_v;
      // The detections delivered by now, over UDP; the tick waits until the receiver has passed them on.
      game::Detection d[16];
      const std::size_t n = cameras->poll(t, d, 16);
      for (std::size_t i = 0; i < n; ++i) vision.send(d[i]);
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(5);
      for (;;) {
        const tools::TargetLinkCounters k = link.counters();
        if (k.detections >= vision.sent) break;
        CHECK_TEXT(std::chrono::steady_clock::now() < give_up, "the receiver did not take a detection within 5 s");
        std::this_thread::sleep_for(std::chrono::microseconds(50));
      }
      vision.drain();
      // Serves: the next once the robot rests at the ready point for 0.2 s; over 0.2 s after the outcome.
      const bool at_rest = truth.v_mps.norm() < kRestSpeed_mps && (truth.p_m - kReady).norm() < kRestDistance_m;
      if (serving && decided_at < 0.0 && world->outcome() != host_sim::ServeOutcome::kInPlay) decided_at = t;
      const bool over = (decided_at >= 0.0 && t - decided_at >= 0.2) || !world->alive() || t - serve_t0 > 5.0;
      if (serving && over && at_rest) {
        served.push_back({world->outcome(), world->was_hit() ? 1000.0 * world->hit_offset_m() : -1.0});
        serving = false;
      }
      if (!serving) {
        if (!at_rest) {
          rest_since = -1.0;
        } else if (rest_since < 0.0) {
          rest_since = t;
        } else if (t - rest_since >= 0.2) {
          // A reachable serve (SPEC 10): an unreachable one says nothing of the link.
          std::optional<host_sim::Serve> s;
          for (int draw = 0; draw < 20 && !s; ++draw) {
            auto next = launcher->draw();
            CHECK(next.ok());
            if (host_sim::reachable(scene, params.limits, next->initial, t)) s = *next;
          }
          CHECK_TEXT(s.has_value(), "no reachable serve in 20 draws");
          world->serve(s->initial, t);
          serving = true;
          serve_t0 = t;
          decided_at = -1.0;
          rest_since = -1.0;
        }
      }
    }
    (*robot)->begin_tick(tick * 1000U);
    (void)stack->tick();
    (*robot)->advance(tick * 1000U);
    link.publish_clock(c.telemetry().tick, c.motion_time_s());
  }
  vision.drain();
  LONGS_EQUAL(kServes, served.size());
  for (std::size_t i = 0; i < served.size(); ++i) {
    STRCMP_EQUAL_TEXT("return", host_sim::to_string(served[i].outcome), ("serve " + std::to_string(i + 1)).c_str());
    CHECK(served[i].hit_offset_mm >= 0.0 && served[i].hit_offset_mm < 20.0);
  }
  // Every detection went over the link and was taken: the player saw nothing else.
  const tools::TargetLinkCounters k = link.counters();
  const game::PlayerCounters& pc = (*board)->player().counters();
  CHECK(vision.sent > std::uint64_t{100U} * kServes);
  CHECK(k.detections == vision.sent);
  CHECK(k.detections_forwarded == vision.sent);
  CHECK(vision.accepted == vision.sent);
  CHECK(vision.refused == 0U);
  CHECK(pc.detections == vision.sent);
  CHECK(pc.serves == static_cast<std::uint64_t>(kServes));
  CHECK(pc.targets_sent >= static_cast<std::uint64_t>(kServes));
  CHECK(c.mode() == SequencerMode::kMotion);  // no stop on the way
}
