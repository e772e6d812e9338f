#include "bridge/motion/outcome.h"

#include <ostream>

#include "sim/core/error.h"

namespace navbridge::bridge {

std::string_view actionOutcomeName(ActionOutcome outcome) {
  for (const auto& [o, name] : kActionOutcomeNames) {
    if (o == outcome) return name;
  }
  NAVBRIDGE_CHECK(false, "ActionOutcome without a name");
  return {};
}

std::optional<ActionOutcome> parseActionOutcome(std::string_view name) {
  for (const auto& [o, n] : kActionOutcomeNames) {
    if (n == name) return o;
  }
  return std::nullopt;
}

std::ostream& operator<<(std::ostream& os, ActionOutcome outcome) {
  return os << actionOutcomeName(outcome);
}

ActionOutcome planFailureOutcome(PlanStatus status) {
  switch (status) {
    case PlanStatus::kNoPlan:
      return ActionOutcome::kNoPlan;
    case PlanStatus::kStartInCollision:
      return ActionOutcome::kStartInCollision;
    case PlanStatus::kGoalInCollision:
      return ActionOutcome::kGoalInCollision;
    case PlanStatus::kPlanned:
      break;
  }
  NAVBRIDGE_CHECK(false, "planFailureOutcome of a plan that was found");
  return ActionOutcome::kNoPlan;
}

}  // namespace navbridge::bridge
