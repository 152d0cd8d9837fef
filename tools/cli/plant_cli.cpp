#include "tools/cli/plant_cli.hpp"

#include "config/parse.hpp"

namespace robotenis::tools {
namespace {

constexpr double kMinMassScale = 0.01, kMaxMassScale = 10.0;
constexpr double kMaxFriction = 100.0;  // [N m s/rad] and [N m]
constexpr double kMaxEncoderNoiseCounts = 1e6;

}  // namespace

void add_plant_options(CLI::App* app, PlantOptionText& text) {
  app->add_option("--plant-mass-scale", text.mass_scale, "every mass and inertia of the plant times F");
  app->add_option("--friction-viscous", text.friction_viscous, "joint viscous friction [N m s/rad]");
  app->add_option("--friction-coulomb", text.friction_coulomb, "joint Coulomb friction [N m]");
  app->add_option("--encoder-noise", text.encoder_noise, "encoder noise, uniform +-N counts");
}

Result<host_sim::PlantOptions> parse_plant_options(const PlantOptionText& text) {
  using config::parse_in_range;
  host_sim::PlantOptions out;
  ROBOTENIS_ASSIGN_OR_RETURN(out.mass_scale,
                             parse_in_range(text.mass_scale, "--plant-mass-scale", kMinMassScale, kMaxMassScale));
  ROBOTENIS_ASSIGN_OR_RETURN(out.friction_viscous_Nms_per_rad,
                             parse_in_range(text.friction_viscous, "--friction-viscous", 0.0, kMaxFriction));
  ROBOTENIS_ASSIGN_OR_RETURN(out.friction_coulomb_Nm,
                             parse_in_range(text.friction_coulomb, "--friction-coulomb", 0.0, kMaxFriction));
  ROBOTENIS_ASSIGN_OR_RETURN(out.encoder_noise_counts,
                             parse_in_range(text.encoder_noise, "--encoder-noise", 0.0, kMaxEncoderNoiseCounts));
  return out;
}

}  // namespace robotenis::tools
