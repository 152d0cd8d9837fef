#include "tools/fw/board_player.hpp"

namespace robotenis::tools {

Result<std::unique_ptr<BoardPlayer>> BoardPlayer::open(const game::GameScene& scene, const RobotParams& params,
                                                       const game::PlayerConfig& config, ControllerStack& stack,
                                                       const std::string& address, int port) {
  std::unique_ptr<BoardPlayer> b(new BoardPlayer());
  b->player_ = std::make_unique<game::Player>();
  game::PlayerConfig c = config;
  c.vision_to_motion_s = 0.0;  // the vision computer stamps its exposures on the motion clock
  ROBOTENIS_TRY(b->player_->configure(scene, params, c, stack.controller()));
  const Status added = b->player_->add_tasks(stack.scheduler());
  if (added != Status::kOk) return make_error(added, "the player's tasks do not fit the scheduler");
  TargetLinkOptions o;
  o.detections = &b->player_->detections();
  o.take_targets = false;
  Controller& ctl = stack.controller();
  ROBOTENIS_ASSIGN_OR_RETURN(b->link_, TargetLink::open(address, port, ctl.target_inbox(), ctl.target_events(), o));
  return b;
}

}  // namespace robotenis::tools
