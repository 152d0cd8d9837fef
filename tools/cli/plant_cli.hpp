// The plant's command-line options, shared by `robotenis sim` and
// robotenis-plant so that both take the same names, defaults and bounds.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "core/status.hpp"
#include "host_sim/plant.hpp"

namespace robotenis::tools {

struct PlantOptionText {
  std::string mass_scale = "1", friction_viscous = "0", friction_coulomb = "0", encoder_noise = "0";
};

/// --plant-mass-scale, --friction-viscous, --friction-coulomb, --encoder-noise.
void add_plant_options(CLI::App* app, PlantOptionText& text);

/// The options, each checked against its bound; the error names the option.
Result<host_sim::PlantOptions> parse_plant_options(const PlantOptionText& text);

}  // namespace robotenis::tools
