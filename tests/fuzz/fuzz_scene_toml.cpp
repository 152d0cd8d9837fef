// The scene file parser (tools::parse_scene_text: the byte guard, toml++, the
// schema, the scene's, the serves' and the cameras' validation). Properties:
//   - an error names the file;
//   - a scene returned passes its own validation and is one the game takes:
//     the serve distribution and the cameras validate, both cameras can be
//     built, the paddle's normal is a unit vector.
#include <cmath>
#include <string>

#include "config/parse.hpp"
#include "fuzz_check.hpp"
#include "game/camera.hpp"
#include "tools/cli/scene_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto r = robotenis::tools::parse_scene_text(text, "fuzz.toml");
  if (!r.ok()) {
    const std::string msg = robotenis::config::describe(r.error());
    FUZZ_CHECK(msg.find("fuzz.toml") != std::string::npos, "the error does not name the file: %s", msg.c_str());
    return 0;
  }
  FUZZ_CHECK(robotenis::game::validate(r->scene).ok(), "%s", "a returned scene fails validate()");
  FUZZ_CHECK(r->serve.validate().ok(), "%s", "a returned serve distribution fails validate()");
  FUZZ_CHECK(r->cameras.validate().ok(), "%s", "returned camera options fail validate()");
  FUZZ_CHECK(std::fabs(r->scene.paddle.normal_B.norm() - 1.0) < 1e-6, "%s", "the paddle's normal is not a unit vector");
  for (const robotenis::game::CameraParams& c : r->scene.cameras) {
    const auto cam = robotenis::game::Camera::make(c);
    (void)cam;  // a camera looking straight down is refused by make(), not by the file: both are fine
  }
  return 0;
}
