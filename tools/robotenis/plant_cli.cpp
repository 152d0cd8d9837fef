#include "plant_cli.hpp"

#include "cli_common.hpp"

namespace robotenis::tools {

void add_plant_options(CLI::App* app, PlantOptionText& text) {
  app->add_option("--plant-mass-scale", text.mass_scale, "every mass and inertia of the plant times F");
  app->add_option("--friction-viscous", text.friction_viscous, "joint viscous friction [N m s/rad]");
  app->add_option("--friction-coulomb", text.friction_coulomb, "joint Coulomb friction [N m]");
  app->add_option("--encoder-noise", text.encoder_noise, "encoder noise, uniform +-N counts");
}

void parse_plant_options(const PlantOptionText& text, host_sim::PlantOptions& out) {
  out.mass_scale = parse_in_range(text.mass_scale, "--plant-mass-scale", 0.01, 10.0);
  out.friction_viscous_Nms_per_rad = parse_in_range(text.friction_viscous, "--friction-viscous", 0.0, 100.0);
  out.friction_coulomb_Nm = parse_in_range(text.friction_coulomb, "--friction-coulomb", 0.0, 100.0);
  out.encoder_noise_counts = parse_in_range(text.encoder_noise, "--encoder-noise", 0.0, 1e6);
}

}  // namespace robotenis::tools
