#pragma once

// What became of one move of the body: why its plan failed, or how its drive ended. Recorded
// for every agent action (bridge/episode/record.h) under the names of kActionOutcomeNames.

#include <array>
#include <iosfwd>
#include <optional>
#include <string_view>
#include <utility>

#include "bridge/motion/planner.h"

namespace navbridge::bridge {

enum class ActionOutcome {
  kReached,           ///< the body got to the target.
  kNoPlan,            ///< the planner found no path (PlanStatus::kNoPlan).
  kStartInCollision,  ///< the body's start pose is in collision (PlanStatus).
  kGoalInCollision,   ///< the target's floor point is not free for the body (PlanStatus).
  kBlocked,           ///< the body stopped against something.
  kStuck,             ///< the body made no progress for too long.
  kFell,              ///< the body fell (tipped over, or off a ledge).
  kTimeout,           ///< the drive ran out of time before arriving.
  kNumericalFailure,  ///< the physics state became non-finite.
};

/// The one name table: each outcome's name in records and messages.
inline constexpr std::array<std::pair<ActionOutcome, std::string_view>, 9> kActionOutcomeNames{{
    {ActionOutcome::kReached, "reached"},
    {ActionOutcome::kNoPlan, "no-plan"},
    {ActionOutcome::kStartInCollision, "start-in-collision"},
    {ActionOutcome::kGoalInCollision, "goal-in-collision"},
    {ActionOutcome::kBlocked, "blocked"},
    {ActionOutcome::kStuck, "stuck"},
    {ActionOutcome::kFell, "fell"},
    {ActionOutcome::kTimeout, "timeout"},
    {ActionOutcome::kNumericalFailure, "numerical-failure"},
}};

std::string_view actionOutcomeName(ActionOutcome outcome);
/// The outcome called `name`, or nullopt.
std::optional<ActionOutcome> parseActionOutcome(std::string_view name);
/// The outcome of a plan that was not found (`status` other than kPlanned).
ActionOutcome planFailureOutcome(PlanStatus status);
/// Writes the name (test messages, logs).
std::ostream& operator<<(std::ostream& os, ActionOutcome outcome);

}  // namespace navbridge::bridge
