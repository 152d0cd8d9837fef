// The game in the simulation (host_sim/game.hpp, robotenis play): the scene
// file against the SPEC's defaults and its refusals, a handful of serves of
// the default scene with a fixed seed all returned, and the same seed giving
// the same log to the bit.
#include <cmath>
#include <string>
#include <vector>

#include "host_sim/game.hpp"
#include "tools/cli/scene_file.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;

namespace {

const std::string kSceneFile = std::string(ROBOTENIS_SOURCE_DIR) + "/tools/data/scene.toml";

bool same(const Vec3& a, const Vec3& b) { return (a - b).norm() < 1e-12; }

std::string error_text(const Error& e) { return std::string(e.context.data()); }

}  // namespace

TEST_GROUP(SceneFile){};

TEST(SceneFile, TheShippedFileIsTheSpecsScene) {
  const Result<tools::SceneSetup> r = tools::load_scene_file(kSceneFile);
  CHECK_TEXT(r.ok(), r.ok() ? "" : error_text(r.error()).c_str());
  const game::GameScene d{};
  const game::GameScene& s = r->scene;
  DOUBLES_EQUAL(d.ball.mass_kg, s.ball.mass_kg, 0);
  DOUBLES_EQUAL(d.ball.radius_m, s.ball.radius_m, 0);
  DOUBLES_EQUAL(d.ball.inertia_factor, s.ball.inertia_factor, 1e-15);
  DOUBLES_EQUAL(d.ball.drag_coefficient, s.ball.drag_coefficient, 0);
  DOUBLES_EQUAL(d.ball.lift_coefficient, s.ball.lift_coefficient, 0);
  DOUBLES_EQUAL(d.table.contact.restitution, s.table.contact.restitution, 0);
  DOUBLES_EQUAL(d.table.contact.friction, s.table.contact.friction, 0);
  DOUBLES_EQUAL(d.table.net_height_m, s.table.net_height_m, 0);
  CHECK(same(d.paddle.offset_B, s.paddle.offset_B));
  CHECK(same(d.paddle.normal_B, s.paddle.normal_B));
  DOUBLES_EQUAL(d.paddle.contact.restitution, s.paddle.contact.restitution, 0);
  DOUBLES_EQUAL(d.paddle.contact.friction, s.paddle.contact.friction, 0);
  CHECK(same(d.frames.base_origin_T, s.frames.base_origin_T));
  for (std::size_t i = 0; i < 2; ++i) {
    CHECK(same(d.cameras[i].centre_T, s.cameras[i].centre_T));
    CHECK(same(d.cameras[i].look_at_T, s.cameras[i].look_at_T));
    DOUBLES_EQUAL(d.cameras[i].focal_px, s.cameras[i].focal_px, 0);
  }
  CHECK(same(d.aim_T, s.aim_T));
  const host_sim::ServeParams sv{};
  DOUBLES_EQUAL(sv.bounce_x_min_m, r->serve.bounce_x_min_m, 0);
  DOUBLES_EQUAL(sv.flight_time_max_s, r->serve.flight_time_max_s, 0);
  DOUBLES_EQUAL(sv.spin_y_min_rev_s, r->serve.spin_y_min_rev_s, 0);
  DOUBLES_EQUAL(sv.launcher_y_max_m, r->serve.launcher_y_max_m, 0);
  const host_sim::CameraSimParams c{};
  DOUBLES_EQUAL(c.latency_s, r->cameras.latency_s, 1e-15);
  DOUBLES_EQUAL(c.dropout, r->cameras.dropout, 0);
  DOUBLES_EQUAL(c.sigma_px, r->cameras.sigma_px, 0);
  DOUBLES_EQUAL(c.rate_hz, r->cameras.rate_hz, 0);
}

TEST(SceneFile, AWrongEntryIsRefusedNamingTheFileAndTheKey) {
  struct Case {
    const char* text;
    const char* says;
  };
  const Case cases[] = {
      {"[ball]\nmass = 1\n", "unknown key ball.mass"},
      {"[court]\n", "unknown section [court]"},
      {"[table]\nrestitution = 1.5\n", "table.restitution must be in [0, 1]"},
      {"[serve]\nbounce_x_m = [-0.5, -0.9]\n", "serve.bounce_x_m: expected [min, max] with min <= max"},
      {"[paddle]\nnormal = [0, 0, 0]\n", "paddle.normal must be a unit vector"},
      {"[cameras]\nrate_hz = \"fast\"\n", "cameras.rate_hz: expected a finite number"},
      {"[aim]\npoint_m = [1, 2]\n", "aim.point_m: expected an array of 3 numbers"},
      {"[ball\n", "scene file 'x.toml' line 1"},
  };
  for (const Case& c : cases) {
    const Result<tools::SceneSetup> r = tools::parse_scene_text(c.text, "x.toml");
    CHECK_TEXT(!r.ok(), c.text);
    const std::string text = error_text(r.error());
    CHECK_TEXT(text.find(c.says) != std::string::npos, (text + " | expected: " + c.says).c_str());
    CHECK_TEXT(text.find("x.toml") != std::string::npos, text.c_str());
  }
}

TEST_GROUP(Play){};

TEST(Play, AHandfulOfServesWithAFixedSeedAreAllReturned) {
  host_sim::PlayOptions o;
  o.serves = 5;
  o.seed = 7;
  host_sim::PlaySummary p;
  std::vector<host_sim::PlayLogRow> log;
  const Result<void> r = host_sim::run_play(RobotParams{}, o, p, &log);
  CHECK_TEXT(r.ok(), r.ok() ? "" : error_text(r.error()).c_str());
  CHECK_EQUAL(5, p.serves);
  CHECK_EQUAL(5, p.reachable);
  CHECK_EQUAL(5, p.returns);
  CHECK_EQUAL(0U, p.sim.overruns + p.sim.saturated_ticks[0] + p.sim.saturated_ticks[1] + p.sim.saturated_ticks[2]);
  CHECK(!p.sim.stop.limit_touched);
  CHECK(p.sim.completed);
  // Every detection reached the estimator, and it used them all.
  CHECK(p.player.detections > 0);
  CHECK_EQUAL(0U, p.detections_dropped);
  CHECK_EQUAL(0U, p.player.detections_refused);
  // The log: a row a tick, the serves' events in it.
  CHECK(!log.empty());
  int hits = 0, serves = 0;
  for (const host_sim::PlayLogRow& row : log) {
    hits += std::string(row.event) == "hit" ? 1 : 0;
    serves += std::string(row.event) == "serve" ? 1 : 0;
  }
  CHECK_EQUAL(5, serves);
  CHECK_EQUAL(5, hits);
}

TEST(Play, TheSameSeedGivesTheSameLog) {
  host_sim::PlayOptions o;
  o.serves = 2;
  o.seed = 11;
  host_sim::PlaySummary a, b;
  std::vector<host_sim::PlayLogRow> la, lb;
  CHECK(host_sim::run_play(RobotParams{}, o, a, &la).ok());
  CHECK(host_sim::run_play(RobotParams{}, o, b, &lb).ok());
  CHECK_EQUAL(la.size(), lb.size());
  for (std::size_t i = 0; i < la.size(); ++i) {
    CHECK(la[i].ball == lb[i].ball);
    CHECK(la[i].paddle == lb[i].paddle);
    CHECK(la[i].est == lb[i].est);
    CHECK(std::string(la[i].event) == lb[i].event);
  }
  CHECK_EQUAL(a.returns, b.returns);
  // Another seed, other serves.
  o.seed = 12;
  host_sim::PlaySummary c;
  std::vector<host_sim::PlayLogRow> lc;
  CHECK(host_sim::run_play(RobotParams{}, o, c, &lc).ok());
  CHECK(lc.size() != la.size() || lc[lc.size() / 2].ball != la[la.size() / 2].ball);
}
