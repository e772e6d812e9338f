// Action outcomes (bridge/motion/outcome.h): one name each, parsed back, and the outcome of a
// plan that was not found.

#include "bridge/motion/outcome.h"

#include <gtest/gtest.h>

#include <set>
#include <sstream>
#include <string>

namespace navbridge::bridge {
namespace {

TEST(ActionOutcome, EveryOutcomeHasOneNameThatParsesBack) {
  std::set<std::string_view> names;
  for (const auto& [outcome, name] : kActionOutcomeNames) {
    EXPECT_EQ(actionOutcomeName(outcome), name);
    EXPECT_EQ(parseActionOutcome(name), outcome);
    EXPECT_TRUE(names.insert(name).second) << name << " is used twice";
  }
  EXPECT_EQ(names.size(), static_cast<std::size_t>(ActionOutcome::kNumericalFailure) + 1);
  EXPECT_EQ(actionOutcomeName(ActionOutcome::kReached), "reached");
  EXPECT_EQ(actionOutcomeName(ActionOutcome::kNumericalFailure), "numerical-failure");
}

TEST(ActionOutcome, UnknownNamesParseToNothing) {
  EXPECT_EQ(parseActionOutcome(""), std::nullopt);
  EXPECT_EQ(parseActionOutcome("Reached"), std::nullopt);
  EXPECT_EQ(parseActionOutcome("no_plan"), std::nullopt);
  EXPECT_EQ(parseActionOutcome("planned"), std::nullopt);
}

TEST(ActionOutcome, StreamsItsName) {
  std::ostringstream os;
  os << ActionOutcome::kGoalInCollision << " " << ActionOutcome::kStuck;
  EXPECT_EQ(os.str(), "goal-in-collision stuck");
}

TEST(ActionOutcome, PlanFailuresMapToTheirOutcomes) {
  EXPECT_EQ(planFailureOutcome(PlanStatus::kNoPlan), ActionOutcome::kNoPlan);
  EXPECT_EQ(planFailureOutcome(PlanStatus::kStartInCollision), ActionOutcome::kStartInCollision);
  EXPECT_EQ(planFailureOutcome(PlanStatus::kGoalInCollision), ActionOutcome::kGoalInCollision);
  // The plan status and the outcome share their names.
  for (PlanStatus s :
       {PlanStatus::kNoPlan, PlanStatus::kStartInCollision, PlanStatus::kGoalInCollision}) {
    EXPECT_EQ(actionOutcomeName(planFailureOutcome(s)), planStatusName(s));
  }
}

TEST(ActionOutcomeDeathTest, APlanThatWasFoundHasNoFailureOutcome) {
  EXPECT_DEATH((void)planFailureOutcome(PlanStatus::kPlanned), "plan that was found");
}

}  // namespace
}  // namespace navbridge::bridge
