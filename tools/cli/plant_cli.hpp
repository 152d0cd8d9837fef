// The plant's command-line options, shared by `robotenis sim`, `robotenis play`
// and robotenis-plant so that all take the same names, defaults and bounds.
#pragma once

#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "core/status.hpp"
#include "host_sim/plant.hpp"
#include "params/robot_params.hpp"

namespace robotenis::tools {

/// Each option as typed; an empty one was not given and keeps the preset's value.
struct PlantOptionText {
  std::string preset = "ideal";
  std::string mass_scale, friction_viscous, friction_coulomb, encoder_noise;
  std::string payload, feedback_jitter_us, drive_integral_gain, current_lag_us;
  std::string gear_stiffness, gear_backlash_arcmin;
};

/// What makes the MuJoCo engine for --plant mujoco (mujoco::mujoco_engine_factory); null in a
/// program built without MuJoCo.
using EngineMaker = std::shared_ptr<const host_sim::MultibodyEngineFactory> (*)();

/// --plant ideal|realistic|mujoco, and the knobs that override it: --plant-mass-scale,
/// --friction-viscous, --friction-coulomb, --encoder-noise, --payload,
/// --feedback-jitter, --drive-integral-gain, --current-lag, --gear-stiffness,
/// --gear-backlash.
void add_plant_options(CLI::App* app, PlantOptionText& text);

/// The preset for `params`, then each given option checked against its bound
/// (the error names the option). `mujoco` null: --plant mujoco says the program has no MuJoCo.
/// --plant mujoco is the ideal plant with MuJoCo integrating the mechanism; it refuses the
/// options it does not model (a PI loop, a current lag, an elastic gear), naming the option.
Result<host_sim::PlantOptions> parse_plant_options(const PlantOptionText& text, const RobotParams& params,
                                                   EngineMaker mujoco = nullptr);

/// One line on what the plant adds to the ideal one ("" for the ideal plant), for the run's header.
std::string describe_plant(const host_sim::PlantOptions& o);

}  // namespace robotenis::tools
