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
  const Eigen::Vector2d x = sim.position(), v = sim.velocity();
  const double dx = x.x() - pad_centre_;
  const double height = x.y() - LanderConstants::kTouchdownY;
  const double turn = std::max(p_.turn_height, 1e-3);
  const double x_ref = p_.offset * std::clamp(height / turn, 0.0, 1.0);
  // Near the ground, creep over the pad and kill the drift the legs cannot take.
  const bool low = height < 2.0;
  const double vx_limit = low ? 0.5 : 2.5;
  const double vx_ref = std::clamp(-0.6 * (dx - x_ref), -vx_limit, vx_limit);
  // A positive tilt points the main engine's thrust towards −x.
  const double tilt_limit = height < 0.5 ? 0.1 : (low ? 0.3 : 0.45);
  const double angle_ref = std::clamp(0.35 * (v.x() - vx_ref), -tilt_limit, tilt_limit);
  double vy_ref = -(p_.descent_speed + p_.descent_gain * std::max(height, 0.0));
  // Not over the pad yet, or drifting, near the ground: hold height until not.
  if (low && (std::abs(dx) > 1.2 || std::abs(v.x()) > 0.6)) vy_ref = std::max(vy_ref, -0.2);
  LanderAction a;
  // Hover needs about 57 % power, i.e. main ≈ 0.14; tilt needs more.
  a.main = 0.14 / std::max(std::cos(sim.angle()), 0.5) + 2.5 * (vy_ref - v.y());
  a.lateral = std::clamp(-10.0 * (angle_ref - sim.angle()) + 4.0 * sim.angular_velocity(), -1.0, 1.0);
  return a;
}

}  // namespace cred
