#include "tools/cli/plant_cli.hpp"

#include <cmath>
#include <cstdio>
#include <utility>

#include "config/parse.hpp"

namespace robotenis::tools {
namespace {

constexpr double kMinMassScale = 0.01, kMaxMassScale = 10.0;
constexpr double kMaxFriction = 100.0;  // [N m s/rad] and [N m]
constexpr double kMaxEncoderNoiseCounts = 1e6;
constexpr double kMaxPayload_kg = 10.0;
constexpr double kMaxJitter_us = 100.0;
constexpr double kMaxIntegralGain = 1e6;  // [N m/rad]
constexpr double kMaxCurrentLag_us = 10000.0;
constexpr double kMinGearStiffness = 100.0, kMaxGearStiffness = 1e7;  // [N m/rad]; 0 = rigid
constexpr double kMaxBacklash_arcmin = 60.0;
constexpr double kArcmin_rad = kPi / (180.0 * 60.0);

// Overrides `out` with the option's value when it was given.
Result<void> take(const std::string& text, const char* what, double lo, double hi, double scale, double& out) {
  if (text.empty()) return {};
  ROBOTENIS_ASSIGN_OR_RETURN(const double v, config::parse_in_range(text, what, lo, hi));
  out = v * scale;
  return {};
}

}  // namespace

void add_plant_options(CLI::App* app, PlantOptionText& text) {
  app->add_option("--plant", text.preset,
                  "the plant: ideal (eq. 10 drives, rigid gears), realistic (PI drives, current lag, elastic gears "
                  "with backlash, friction, +100 g payload, encoder noise and jitter) or mujoco (the ideal plant "
                  "with MuJoCo integrating the mechanism); the options below override it")
      ->default_str("ideal");
  app->add_option("--plant-mass-scale", text.mass_scale, "every mass and inertia of the plant times F (default 1)");
  app->add_option("--friction-viscous", text.friction_viscous, "joint viscous friction [N m s/rad]");
  app->add_option("--friction-coulomb", text.friction_coulomb, "joint Coulomb friction [N m]");
  app->add_option("--encoder-noise", text.encoder_noise, "encoder noise, uniform +-N counts");
  app->add_option("--payload", text.payload, "a payload on the platform the controller does not know [kg]");
  app->add_option("--feedback-jitter", text.feedback_jitter_us, "the encoder sample's time jitter, uniform +-J [us]");
  app->add_option("--drive-integral-gain", text.drive_integral_gain,
                  "the drives' velocity loop as a PI with this K_I [N m/rad] (0: eq. 10's P loop)");
  app->add_option("--current-lag", text.current_lag_us, "the drives' current loop as a first-order lag [us]");
  app->add_option("--gear-stiffness", text.gear_stiffness,
                  "an elastic gear of this torsional stiffness [N m/rad], joint side (0: rigid)");
  app->add_option("--gear-backlash", text.gear_backlash_arcmin, "the gear's total play [arcmin] (needs a stiffness)");
}

Result<host_sim::PlantOptions> parse_plant_options(const PlantOptionText& text, const RobotParams& params,
                                                   EngineMaker mujoco) {
  host_sim::PlantOptions out;
  if (text.preset == "realistic") {
    out = host_sim::realistic_plant_options(params);
  } else if (text.preset == "mujoco") {
    if (mujoco == nullptr) return make_error(Status::kInvalidArgument, "--plant mujoco: built without MuJoCo");
    // MuJoCo integrates the mechanism only: the drive's and the gear's own states are the plant's RK4's.
    const std::pair<const std::string*, const char*> unmodelled[] = {
        {&text.drive_integral_gain, "--drive-integral-gain"},
        {&text.current_lag_us, "--current-lag"},
        {&text.gear_stiffness, "--gear-stiffness"},
        {&text.gear_backlash_arcmin, "--gear-backlash"}};
    for (const auto& [given, name] : unmodelled) {
      if (!given->empty()) {
        return make_error(Status::kInvalidArgument, "--plant mujoco does not model %s (eq. 10 drives, rigid gears)",
                          name);
      }
    }
    if (params.drive.velocity_integral_gain_Nm_per_rad > 0.0 || params.drive.gear_stiffness_Nm_per_rad > 0.0) {
      return make_error(Status::kInvalidArgument,
                        "--plant mujoco does not model the robot file's PI drive or elastic gear");
    }
    out.engine = mujoco();
  } else if (text.preset != "ideal") {
    return make_error(Status::kInvalidArgument, "--plant: '%s' is not one of ideal, realistic, mujoco",
                      text.preset.c_str());
  }
  ROBOTENIS_TRY(take(text.mass_scale, "--plant-mass-scale", kMinMassScale, kMaxMassScale, 1.0, out.mass_scale));
  ROBOTENIS_TRY(
      take(text.friction_viscous, "--friction-viscous", 0.0, kMaxFriction, 1.0, out.friction_viscous_Nms_per_rad));
  ROBOTENIS_TRY(take(text.friction_coulomb, "--friction-coulomb", 0.0, kMaxFriction, 1.0, out.friction_coulomb_Nm));
  ROBOTENIS_TRY(
      take(text.encoder_noise, "--encoder-noise", 0.0, kMaxEncoderNoiseCounts, 1.0, out.encoder_noise_counts));
  ROBOTENIS_TRY(take(text.payload, "--payload", 0.0, kMaxPayload_kg, 1.0, out.payload_kg));
  ROBOTENIS_TRY(take(text.feedback_jitter_us, "--feedback-jitter", 0.0, kMaxJitter_us, 1e-6, out.feedback_jitter_s));
  ROBOTENIS_TRY(take(text.drive_integral_gain, "--drive-integral-gain", 0.0, kMaxIntegralGain, 1.0,
                     out.drive.integral_gain_Nm_per_rad));
  ROBOTENIS_TRY(take(text.current_lag_us, "--current-lag", 0.0, kMaxCurrentLag_us, 1e-6, out.drive.current_lag_s));
  if (!text.gear_stiffness.empty()) {
    ROBOTENIS_ASSIGN_OR_RETURN(const double k,
                               config::parse_in_range(text.gear_stiffness, "--gear-stiffness", 0.0, kMaxGearStiffness));
    if (k != 0.0 && k < kMinGearStiffness) {
      return make_error(Status::kInvalidArgument, "--gear-stiffness: %g is below %g N m/rad (0 for a rigid gear)", k,
                        kMinGearStiffness);
    }
    // 0: a rigid gear, whatever the preset or the robot file say (the defaults take the robot file's).
    if (k == 0.0) out.gear = host_sim::GearOptions{};
    out.gear.stiffness_Nm_per_rad = k;  // the rotor's share of I_t, if none is set, is Plant::configure's
  }
  ROBOTENIS_TRY(
      take(text.gear_backlash_arcmin, "--gear-backlash", 0.0, kMaxBacklash_arcmin, kArcmin_rad, out.gear.backlash_rad));
  const double stiffness =
      out.gear.stiffness_Nm_per_rad < 0.0 ? params.drive.gear_stiffness_Nm_per_rad : out.gear.stiffness_Nm_per_rad;
  if (out.gear.backlash_rad > 0.0 && stiffness <= 0.0) {
    return make_error(Status::kInvalidArgument, "--gear-backlash needs an elastic gear (--gear-stiffness)");
  }
  return out;
}

std::string describe_plant(const host_sim::PlantOptions& o) {
  std::string out;
  char buf[96];
  const auto add = [&](const char* fmt, double v) {
    (void)std::snprintf(buf, sizeof buf, fmt, v);  // a short label: never cut
    out += out.empty() ? "plant: " : ", ";
    out += buf;
  };
  if (o.engine) {
    out += "plant: ";
    out += o.engine->name();
    out += " multibody";
  }
  if (o.mass_scale != 1.0) add("masses x %g", o.mass_scale);
  if (o.payload_kg > 0.0) add("payload %g kg", o.payload_kg);
  if (o.drive.integral_gain_Nm_per_rad > 0.0) add("PI drives (K_I %g N m/rad)", o.drive.integral_gain_Nm_per_rad);
  if (o.drive.current_lag_s > 0.0) add("current lag %g us", o.drive.current_lag_s * 1e6);
  if (o.gear.stiffness_Nm_per_rad > 0.0) add("gear %g N m/rad", o.gear.stiffness_Nm_per_rad);
  if (o.gear.backlash_rad > 0.0) add("play %.2g arcmin", o.gear.backlash_rad / kArcmin_rad);
  if (o.friction_coulomb_Nm > 0.0) add("Coulomb %g N m", o.friction_coulomb_Nm);
  if (o.friction_viscous_Nms_per_rad > 0.0) add("viscous %g N m s/rad", o.friction_viscous_Nms_per_rad);
  if (o.encoder_noise_counts > 0.0) add("encoder noise +-%g counts", o.encoder_noise_counts);
  if (o.feedback_jitter_s > 0.0) add("jitter +-%g us", o.feedback_jitter_s * 1e6);
  return out;
}

}  // namespace robotenis::tools
