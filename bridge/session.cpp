#include "bridge/session.h"

#include <utility>

namespace navbridge::bridge {

// The agent of the worker's EpisodeRunner::run: publishes each observation and waits for the
// caller's action.
class EmbodiedSession::RelayAgent : public agent::Agent {
 public:
  RelayAgent(EmbodiedSession& session, std::string name)
      : session_(session), name_(std::move(name)) {}
  std::string name() const override { return name_; }
  void reset(const agent::EpisodeStart&) override {}
  agent::Action act(const agent::Observation& obs) override {
    std::unique_lock<std::mutex> lock(session_.mutex_);
    session_.obs_ = obs;
    session_.phase_ = Phase::kWaitingAction;
    session_.cv_.notify_all();
    session_.cv_.wait(lock, [&] { return session_.phase_ == Phase::kRunning || session_.quit_; });
    if (session_.quit_) return agent::Action::Stop();
    return session_.action_;
  }

 private:
  EmbodiedSession& session_;
  std::string name_;
};

EmbodiedSession::EmbodiedSession(const EmbodiedWorld& world, BridgeConfig config)
    : world_(world), runner_(world, std::move(config)) {
  runner_.setStepObserver([this](const PoseSample& pose, const ActionRecord* last) {
    // Runs on the worker, before act() takes the lock; the caller is waiting, so no race.
    pose_ = pose;
    has_last_ = last != nullptr;
    if (last) last_ = *last;
  });
  thread_ = std::thread([this] { work(); });
}

EmbodiedSession::~EmbodiedSession() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    quit_ = true;
    cv_.notify_all();
  }
  thread_.join();
}

void EmbodiedSession::work() {
  for (;;) {
    Episode episode;
    std::uint64_t seed = 0;
    std::string name;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [&] { return pending_.has_value() || quit_; });
      if (quit_) return;
      episode = std::move(*pending_);
      pending_.reset();
      seed = seed_;
      name = agent_name_;
    }
    RelayAgent relay(*this, name);
    EpisodeRecord rec;
    try {
      rec = runner_.run(episode, relay, seed);
    } catch (const std::exception& e) {
      rec = EpisodeRecord{};
      rec.instr_id = episode.instr_id;
      rec.scan = episode.scan;
      rec.mode = bridgeModeName(runner_.config().mode);
      rec.agent = name;
      rec.end = "error";
      rec.error = e.what();
      rec.first_failure = "error";
    }
    std::lock_guard<std::mutex> lock(mutex_);
    record_ = std::move(rec);
    if (!record_.actions.empty()) {
      last_ = record_.actions.back();
      has_last_ = true;
    }
    if (!record_.trajectory.empty()) pose_ = record_.trajectory.back();
    phase_ = Phase::kDone;
    cv_.notify_all();
  }
}

void EmbodiedSession::finishEpisode() {
  // Ends a running episode with STOP and waits for its record.
  std::unique_lock<std::mutex> lock(mutex_);
  while (phase_ == Phase::kWaitingAction || phase_ == Phase::kRunning) {
    if (phase_ == Phase::kWaitingAction) {
      action_ = agent::Action::Stop();
      phase_ = Phase::kRunning;
      cv_.notify_all();
    }
    cv_.wait(lock, [&] { return phase_ != Phase::kRunning; });
  }
}

void EmbodiedSession::reset(const Episode& episode, std::uint64_t seed,
                            const std::string& agent_name) {
  finishEpisode();
  std::unique_lock<std::mutex> lock(mutex_);
  pending_ = episode;
  seed_ = seed;
  agent_name_ = agent_name;
  has_last_ = false;
  record_ = EpisodeRecord{};
  phase_ = Phase::kRunning;
  cv_.notify_all();
  cv_.wait(lock, [&] { return phase_ != Phase::kRunning; });
}

bool EmbodiedSession::step(const agent::Action& action) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (phase_ != Phase::kWaitingAction) return false;
  action_ = action;
  phase_ = Phase::kRunning;
  cv_.notify_all();
  cv_.wait(lock, [&] { return phase_ != Phase::kRunning; });
  return phase_ == Phase::kWaitingAction;
}

}  // namespace navbridge::bridge
