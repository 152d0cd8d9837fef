// The game on the board (robotenis-fw --play): the firmware's player (ball
// estimator and hit planner, tasks of the controller's scheduler, the same code
// as in `robotenis play`) fed by camera detections from the vision computer over
// UDP (the target protocol's detection message, docs/target-protocol.md), and
// sending its hits as targets into the controller's inbox.
//
// The receiver takes detections only: the player is the one producer of the
// controller's target inbox, so a target that arrives is refused, not ready.
// The exposures are stamped on the motion clock (the acknowledgements carry it),
// so the player's vision_to_motion_s is 0 here.
#pragma once

#include <memory>
#include <string>

#include "core/status.hpp"
#include "game/player.hpp"
#include "game/scene.hpp"
#include "params/robot_params.hpp"
#include "system/controller_stack.hpp"
#include "tools/fw/target_link.hpp"

namespace robotenis::tools {

class BoardPlayer {
 public:
  /// Configures a player for `scene` on `stack` (assembled, not yet started), adds its tasks to
  /// the stack's scheduler and opens the receiver on `address`:`port` (port 0: any free one).
  /// Call it before ControllerStack::start_targets.
  /// @retval the scene's or the player's configuration error, the scheduler's, the link's
  static Result<std::unique_ptr<BoardPlayer>> open(const game::GameScene& scene, const RobotParams& params,
                                                   const game::PlayerConfig& config, ControllerStack& stack,
                                                   const std::string& address, int port);
  BoardPlayer(const BoardPlayer&) = delete;
  BoardPlayer& operator=(const BoardPlayer&) = delete;
  ~BoardPlayer() = default;  // the link first (declared last): its thread writes into the player's inbox

  const game::Player& player() const { return *player_; }
  TargetLink& link() { return *link_; }
  const TargetLink& link() const { return *link_; }

 private:
  BoardPlayer() = default;
  std::unique_ptr<game::Player> player_;  // before the link: the link writes into its inbox
  std::unique_ptr<TargetLink> link_;
};

}  // namespace robotenis::tools
