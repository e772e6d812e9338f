#include "bridge/episode/session.h"

#include <exception>

namespace navbridge::bridge {

EmbodiedSession::EmbodiedSession(const EmbodiedWorld& world, BridgeConfig config)
    : world_(world), runner_(world, std::move(config)) {}

void EmbodiedSession::fail(const Episode& episode, const std::string& agent_name,
                           const char* what) {
  EpisodeRecord rec;
  rec.instr_id = episode.instr_id;
  rec.scan = episode.scan;
  rec.mode = runner_.config().mode;
  rec.agent = agent_name;
  rec.end = EpisodeEnd::kError;
  rec.error = what;
  rec.first_failure = "error";
  error_ = std::move(rec);
}

void EmbodiedSession::reset(const Episode& episode, std::uint64_t seed,
                            const std::string& agent_name, agent::ActionSpace space) {
  if (!done()) step(agent::Action::Stop());
  error_.reset();
  episode_ = episode;
  agent_name_ = agent_name;
  try {
    runner_.reset(episode, seed, agent_name, space);
  } catch (const std::exception& e) {
    fail(episode, agent_name, e.what());
  }
}

bool EmbodiedSession::step(const agent::Action& action) {
  if (done()) return false;
  try {
    runner_.step(action);
  } catch (const std::exception& e) {
    fail(episode_, agent_name_, e.what());
  }
  return !done();
}

const ActionRecord* EmbodiedSession::lastAction() const {
  // The runner's record holds the actions executed so far, also when the episode then failed.
  const auto& actions = runner_.record().actions;
  return actions.empty() ? nullptr : &actions.back();
}

}  // namespace navbridge::bridge
