// The table-tennis scene file (`robotenis play --scene FILE`): the scene of
// SPEC section 10 (ball, table, paddle, frames, cameras, aim point) and what
// only the simulated world has (the serve distribution, the cameras' noise,
// dropouts and latency). Keys that are absent keep the SPEC's value; unknown
// keys, wrong types and out-of-domain values are errors that name the file
// and the key. tools/data/scene.toml lists every key with its default.
#pragma once

#include <cstddef>
#include <string>

#include "core/status.hpp"
#include "game/scene.hpp"
#include "host_sim/world/cameras.hpp"
#include "host_sim/world/serve.hpp"

namespace robotenis::tools {

/// The largest scene file read [bytes].
inline constexpr std::size_t kMaxSceneFileBytes = std::size_t{64} * 1024U;

struct SceneSetup {
  game::GameScene scene{};
  host_sim::ServeParams serve{};
  host_sim::CameraSimParams cameras{};  // rate and noise equal to the scene's (the estimator assumes them)
};

/// The scene of the file at `path`, validated.
Result<SceneSetup> load_scene_file(const std::string& path);
/// The same from the text of a scene file; `name` is used in messages.
Result<SceneSetup> parse_scene_text(const std::string& text, const std::string& name);
/// The scene of --scene FILE, or SPEC 10's when `path` is empty.
Result<SceneSetup> load_scene(const std::string& path);

}  // namespace robotenis::tools
