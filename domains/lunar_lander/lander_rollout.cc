#include "domains/lunar_lander/lander_rollout.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/check.h"
#include "common/seed.h"

namespace cred {

LanderRollout RunLanderRollout(const LunarLanderSimulator::Options& sim_options, const LanderPolicy& policy,
                               const LanderRolloutOptions& options) {
  CRED_CHECK_ARG(std::isfinite(options.epsilon) && options.epsilon >= 0.0 && options.epsilon <= 1.0,
                 "epsilon = " << options.epsilon << " is outside [0, 1]");
  LunarLanderSimulator sim(sim_options);
  const double pad = sim.terrain().pad_centre();
  const double half_pad = (sim.terrain().helipad_x2 - sim.terrain().helipad_x1) / 2.0;
  LanderRollout r;
  double speed_sum = 0.0, offset_sum = 0.0;
  bool touched = false;
  auto measure = [&] {
    if (options.record_path) r.path.push_back(sim.position());
    if (!touched && (sim.leg_contact(0) || sim.leg_contact(1))) {
      touched = true;
      r.touchdown_velocity = sim.velocity();
      r.touchdown_angle = sim.angle();
      r.soft_touchdown = !sim.lander_contact() && std::abs(r.touchdown_velocity.y()) < 1.0 &&
                         std::abs(r.touchdown_velocity.x()) < 0.8 && std::abs(r.touchdown_angle) < 0.2 &&
                         std::abs(sim.position().x() - pad) < half_pad;
    }
    if (!touched) {
      speed_sum += -sim.velocity().y();
      offset_sum += sim.position().x() - pad;
      ++r.descent_steps;
    }
  };
  measure();
  for (int step = 0; !sim.done(); ++step) {
    LanderAction action;
    if (options.epsilon > 0.0 &&
        static_cast<double>(DeriveSeed(options.seed, 2 * static_cast<uint64_t>(step)) >> 11) * 0x1.0p-53 <
            options.epsilon) {
      action = ToContinuous(static_cast<LanderDiscreteAction>(
          DeriveSeed(options.seed, 2 * static_cast<uint64_t>(step) + 1) % 4));
    } else {
      action = policy(sim, step);
    }
    sim.Step(action);
    measure();
    if (options.stop_at_touchdown && touched) break;
  }
  r.termination = sim.termination();
  r.steps = sim.steps();
  r.final_offset = sim.position().x() - pad;
  const int n = std::max(1, r.descent_steps);
  r.features << speed_sum / n / kLanderSpeedScale, offset_sum / n / kLanderOffsetScale;
  const bool settled = r.termination == LanderTermination::kAtRest;
  const bool on_pad = std::abs(r.final_offset) <= half_pad;
  r.landed = settled && on_pad && sim.leg_contact(0) && sim.leg_contact(1) && !sim.lander_contact();
  if (!r.landed) {
    std::ostringstream note;
    if (!settled) {
      note << "the episode ended: " << TerminationName(r.termination);
    } else if (!on_pad) {
      note << "came to rest " << std::abs(r.final_offset) << " m from the pad centre, off the pad";
    } else {
      note << "came to rest without both legs down";
    }
    note << " after " << r.steps << " steps";
    r.note = note.str();
  }
  return r;
}

LanderAction LandingController::Act(const LunarLanderSimulator& sim) const {
  if (sim.leg_contact(0) || sim.leg_contact(1)) return {};  // down: let the legs take it
  using C = LanderConstants;
  const Eigen::Vector2d x = sim.position(), v = sim.velocity();
  const double dx = x.x() - pad_centre_;
  const double height = x.y() - C::kTouchdownY;
  // Hold the offset until the height left, at the descent speed, is what the
  // way back at kReturnSpeed needs (with a margin); then glide to the
  // touchdown point, reaching it kSettleHeight above the pad.
  constexpr double kReturnSpeed = 2.0, kSettleHeight = 1.0;
  const double back = std::abs(p_.offset - p_.touchdown_offset);
  const double return_height = kSettleHeight + 0.5 + 1.3 * std::max(p_.descent_speed, 0.3) * back / kReturnSpeed;
  const double glide = std::clamp((height - kSettleHeight) / (return_height - kSettleHeight), 0.0, 1.0);
  const double x_ref = p_.touchdown_offset + (p_.offset - p_.touchdown_offset) * glide;
  // Near the ground, creep and kill the drift the legs cannot take.
  const bool low = height < 2.0;
  const double vx_limit = low ? 0.3 : 3.0;
  const double vx_ref = std::clamp(-0.8 * (dx - x_ref), -vx_limit, vx_limit);
  // A positive tilt points the main engine's thrust towards −x; the planner
  // simulates the wind, so its controller may cancel the wind it knows.
  const double tilt_limit = height < 0.5 ? 0.1 : (low ? 0.3 : 0.5);
  const double wind_tilt = std::atan(sim.last_wind_force() / (sim.mass() * -C::kGravity));
  const double angle_ref = std::clamp(wind_tilt + 0.35 * (v.x() - vx_ref), -tilt_limit, tilt_limit);
  // Descend at the set speed, braking at 1.2 m/s² to touch down at 0.3 m/s.
  double vy_ref = -std::min(p_.descent_speed, std::sqrt(0.3 * 0.3 + 2.0 * 1.2 * std::max(height, 0.0)));
  // Ground higher than the pad between here and the pad: keep the legs 1.5 m above it.
  const LanderTerrain& t = sim.terrain();
  const double span_lo = std::min(x.x(), pad_centre_) - 1.0, span_hi = std::max(x.x(), pad_centre_) + 1.0;
  double top = t.helipad_y;
  for (int i = 0; i < C::kChunks; ++i)
    if (t.x[i] >= span_lo && t.x[i] <= span_hi) top = std::max(top, t.y[i]);
  const double clearance = x.y() - C::kLegDown - top;
  if (top > t.helipad_y + 1e-6 && clearance < 1.5) vy_ref = std::max(vy_ref, 0.5 * (1.5 - clearance));
  // Not over the pad yet, or drifting, near the ground: hold height until
  // not, or until the episode's time limit (1000 steps) is near.
  if (low && (std::abs(dx) > 1.2 || std::abs(v.x()) > 0.4) && sim.steps() < 850) vy_ref = std::max(vy_ref, 0.0);
  LanderAction a;
  // Hover needs about 57 % power, i.e. main ≈ 0.14; tilt needs more.
  a.main = 0.14 / std::max(std::cos(sim.angle()), 0.5) + 2.5 * (vy_ref - v.y());
  a.lateral = std::clamp(-10.0 * (angle_ref - sim.angle()) + 4.0 * sim.angular_velocity(), -1.0, 1.0);
  return a;
}

}  // namespace cred
