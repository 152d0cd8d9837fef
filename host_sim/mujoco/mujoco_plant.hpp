// MuJoCo as the plant's multibody engine (robotenis sim --plant mujoco): the
// robot's MJCF (mjcf.hpp) stepped forward by MuJoCo, with the loops closed by its
// `connect` equalities, behind host_sim::MultibodyEngine. The plant keeps the rest
// (eq. 10 drives, friction, brakes, encoders, truth): at the start of each substep
// it hands over the arms' joint torques and their slope in the arms' rates; MuJoCo
// takes the torque as qfrc_applied on the three hinges and the slope as the hinges'
// damping, so that eq. (10) follows the rate inside the step as in the plant's RK4.
//
// MuJoCo's settings (docs/mujoco.md, "MuJoCo as the plant"): its step is the
// plant's substep (0.1 ms), RK4; the equalities' softness solref = (2 h, 1),
// MuJoCo's stiffest safe choice, and solimp 0.9999 (a near-hard constraint), the
// solver's tolerance 1e-10, so that the loops stay closed to well under 1 µm.
#pragma once

#include <memory>

#include "core/status.hpp"
#include "host_sim/plant.hpp"
#include "params/robot_params.hpp"

namespace robotenis::mujoco {

/// The factory to put in host_sim::PlantOptions::engine.
std::shared_ptr<const host_sim::MultibodyEngineFactory> mujoco_engine_factory();

}  // namespace robotenis::mujoco
