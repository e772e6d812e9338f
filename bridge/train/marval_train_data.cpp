#include "bridge/train/marval_train.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "agent/dagger_expert.h"
#include "agent/marval/marval_agent.h"
#include "bridge/episode/observations.h"
#include "bridge/episode/runner.h"
#include "bridge/run/nav_graph_view.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "sim/core/rng.h"

// The training data: per-world view features (and their cache), observations, reference and
// rolled-out trajectories, their step samples, and the batch sampler.

namespace navbridge::bridge {
namespace fs = std::filesystem;
namespace marval = agent::marval;

namespace {

constexpr double kSuccessRadiusM = 3.0;

// ---- feature cache ----------------------------------------------------------------------

constexpr char kCacheMagic[8] = {'N', 'B', 'M', 'V', 'F', '0', '0', '1'};

bool readCache(const std::string& file, const std::string& key, MarvalWorld& w) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return false;
  char magic[8];
  in.read(magic, 8);
  if (!in || !std::equal(magic, magic + 8, kCacheMagic)) return false;
  std::uint32_t key_size = 0;
  in.read(reinterpret_cast<char*>(&key_size), sizeof key_size);
  std::string stored(key_size, '\0');
  in.read(stored.data(), key_size);
  if (!in || stored != key) return false;
  const NavGraph& g = *w.graph;
  w.views.assign(static_cast<std::size_t>(g.size()), {});
  w.edges.assign(static_cast<std::size_t>(g.size()), {});
  const auto f = static_cast<std::size_t>(w.feature_size);
  for (int i = 0; i < g.size(); ++i) {
    auto& v = w.views[static_cast<std::size_t>(i)];
    auto& e = w.edges[static_cast<std::size_t>(i)];
    v.resize(marval::kViews * f);
    e.resize(g.neighbours(i).size() * f);
    in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size() * 4));
    in.read(reinterpret_cast<char*>(e.data()), static_cast<std::streamsize>(e.size() * 4));
  }
  return static_cast<bool>(in) && in.peek() == std::char_traits<char>::eof();
}

void writeCache(const std::string& file, const std::string& key, const MarvalWorld& w) {
  const std::string tmp = file + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out.write(kCacheMagic, 8);
    const auto key_size = static_cast<std::uint32_t>(key.size());
    out.write(reinterpret_cast<const char*>(&key_size), sizeof key_size);
    out.write(key.data(), key_size);
    for (std::size_t i = 0; i < w.views.size(); ++i) {
      out.write(reinterpret_cast<const char*>(w.views[i].data()),
                static_cast<std::streamsize>(w.views[i].size() * 4));
      out.write(reinterpret_cast<const char*>(w.edges[i].data()),
                static_cast<std::streamsize>(w.edges[i].size() * 4));
    }
    if (!out) throw InputError(file, "", "cannot write the feature cache");
  }
  fs::rename(tmp, file);
}

double moveHeading(const NavGraph& g, int from, int to, double heading) {
  const Eigen::Vector3d d = g.floorPoint(to) - g.floorPoint(from);
  return d.head<2>().norm() > 0.0 ? headingOf(d.x(), d.y()) : heading;
}

int neighbourIndex(const NavGraph& g, int node, int next) {
  const IndexRange nb = g.neighbours(node);
  for (std::size_t k = 0; k < nb.size(); ++k) {
    if (nb[k] == next) return static_cast<int>(k);
  }
  return -1;
}

}  // namespace

MarvalWorld marvalWorldFeatures(const World& world, const marval::FeatureSettings& fs_,
                                const std::string& cache_file) {
  MarvalWorld w;
  w.name = world.name();
  w.graph = world.graph;
  w.camera_height_m = fs_.camera_height_m;
  w.candidates = parseCandidateOrigin(fs_.candidates, "features");
  ObservationConfig oc;
  oc.render.width = fs_.width;
  oc.render.height = fs_.height;
  oc.render.vfov_deg = fs_.vfov_deg;
  oc.features = fs_.extractor;
  w.feature_size = makeFeatureExtractor(oc.features)->size();
  const std::string key =
      fmt::format("{} {} {}x{} vfov {} cam {} candidates {} nodes {} edges {}", w.name,
                  fs_.extractor, fs_.width, fs_.height, fs_.vfov_deg, fs_.camera_height_m,
                  fs_.candidates, world.graph->size(), world.graph->edgeCount());
  if (!cache_file.empty() && readCache(cache_file, key, w)) return w;
  if (!world.scene) throw InputError(world.dir, "", "MARVAL's features need the world's mesh");
  ViewObserver observer(*world.scene, oc);
  const NavGraph& g = *w.graph;
  const auto f = static_cast<std::size_t>(w.feature_size);
  w.views.assign(static_cast<std::size_t>(g.size()), {});
  w.edges.assign(static_cast<std::size_t>(g.size()), {});
  agent::Observation obs;
  for (int i = 0; i < g.size(); ++i) {
    if (g.neighbours(i).size() == 0) {
      w.views[static_cast<std::size_t>(i)].assign(marval::kViews * f, 0.0f);
      continue;
    }
    const Eigen::Vector3d camera = g.floorPoint(i) + Eigen::Vector3d(0, 0, w.camera_height_m);
    observeCandidates(g, i, candidateOrigin(g, i, g.floorPoint(i), w.camera_height_m, w.candidates),
                      0.0, 0, obs);
    observer.observe(camera, obs);
    auto& v = w.views[static_cast<std::size_t>(i)];
    for (const auto& view : obs.views) v.insert(v.end(), view.feature.begin(), view.feature.end());
    auto& e = w.edges[static_cast<std::size_t>(i)];
    for (const auto& c : obs.candidates) e.insert(e.end(), c.feature.begin(), c.feature.end());
  }
  if (!cache_file.empty()) writeCache(cache_file, key, w);
  return w;
}

agent::Observation marvalObservation(const MarvalWorld& w, int node, double heading_rad, int step) {
  const NavGraph& g = *w.graph;
  agent::Observation obs;
  observeCandidates(g, node,
                    candidateOrigin(g, node, g.floorPoint(node), w.camera_height_m, w.candidates),
                    heading_rad, step, obs);
  const auto f = static_cast<std::size_t>(w.feature_size);
  const auto& views = w.views[static_cast<std::size_t>(node)];
  const auto& edges = w.edges[static_cast<std::size_t>(node)];
  obs.views.resize(marval::kViews);
  for (std::size_t k = 0; k < obs.views.size(); ++k) {
    setViewDirection(static_cast<int>(k), obs.heading_rad, obs.elevation_rad, obs.views[k]);
    obs.views[k].feature.assign(views.begin() + static_cast<std::ptrdiff_t>(k * f),
                                views.begin() + static_cast<std::ptrdiff_t>((k + 1) * f));
  }
  for (std::size_t k = 0; k < obs.candidates.size(); ++k) {
    obs.candidates[k].feature.assign(edges.begin() + static_cast<std::ptrdiff_t>(k * f),
                                     edges.begin() + static_cast<std::ptrdiff_t>((k + 1) * f));
  }
  return obs;
}

MarvalTrajectory referenceTrajectory(const MarvalWorld& w, int world_index, const Episode& e,
                                     const marval::Tokenizer& tokenizer,
                                     const marval::ModelConfig& config) {
  const NavGraph& g = *w.graph;
  MarvalTrajectory t;
  t.world = world_index;
  t.tokens = std::make_shared<const std::vector<int>>(
      tokenizer.encode(e.instruction, config.max_text_tokens));
  t.reference = e.path;
  t.start_heading_rad = e.heading_rad;
  for (const auto& id : e.path) {
    const auto ix = g.find(id);
    if (!ix) throw InputError(e.source, e.field, "viewpoint " + id + " is not in " + w.name);
    t.nodes.push_back(*ix);
  }
  const std::size_t n = t.nodes.size();
  for (std::size_t i = 0; i < n; ++i) {
    const int k = i + 1 < n ? neighbourIndex(g, t.nodes[i], t.nodes[i + 1])
                            : static_cast<int>(g.neighbours(t.nodes[i]).size());
    if (k < 0) throw InputError(e.source, e.field, "the path has a step that is not an edge");
    t.targets.push_back(k);
    const int classes = config.progress_classes;
    t.progress.push_back(n <= 1 ? classes - 1
                                : std::min(classes - 1, static_cast<int>(classes * i / (n - 1))));
  }
  return t;
}

std::vector<marval::StepSample> trajectorySamples(const MarvalWorld& w, const MarvalTrajectory& t) {
  const NavGraph& g = *w.graph;
  std::vector<marval::StepSample> out;
  std::vector<marval::PastStep> history;
  double heading = t.start_heading_rad;
  for (std::size_t i = 0; i < t.nodes.size(); ++i) {
    const agent::Observation obs = marvalObservation(w, t.nodes[i], heading, static_cast<int>(i));
    marval::StepSample s;
    s.tokens = t.tokens;
    s.history = history;
    s.pano = marval::panoOf(obs, w.feature_size);
    s.candidates = marval::candidatesOf(obs, w.feature_size);
    s.target = i < t.targets.size() ? t.targets[i] : -1;
    s.progress = i < t.progress.size() ? t.progress[i] : -1;
    if (i + 1 < t.nodes.size()) {
      const int taken = neighbourIndex(g, t.nodes[i], t.nodes[i + 1]);
      NAVBRIDGE_CHECK(taken >= 0, "a trajectory step that is not an edge");
      history.push_back(marval::pastStepOf(obs, s.pano, taken));
      heading = moveHeading(g, t.nodes[i], t.nodes[i + 1], heading);
    }
    out.push_back(std::move(s));
  }
  return out;
}

MarvalTrajectory rollout(marval::Policy& policy, const MarvalWorld& w, const MarvalTrajectory& t,
                         int max_actions, bool label_expert, bool* success) {
  const NavGraph& g = *w.graph;
  const NavGraphView view(g);
  std::unique_ptr<agent::DaggerExpert> expert;
  if (label_expert) expert = std::make_unique<agent::DaggerExpert>(view, t.reference);
  MarvalTrajectory out;
  out.world = t.world;
  out.tokens = t.tokens;
  out.reference = t.reference;
  out.start_heading_rad = t.start_heading_rad;
  // A Policy is shared read-only; the agent holds only its own episode state.
  std::shared_ptr<const marval::Policy> shared(&policy, [](const marval::Policy*) {});
  marval::MarvalAgent agent(shared);
  agent.resetTokens(t.tokens);
  int node = t.nodes.front();
  double heading = t.start_heading_rad;
  const int goal = *g.find(t.reference.back());
  const int start = node;
  const double start_distance = std::max(1e-6, g.distance(start, goal));
  for (int step = 0; step <= max_actions; ++step) {
    out.nodes.push_back(node);
    if (expert) {
      const agent::ExpertAction a = expert->nextAction(g.viewpointId(node));
      const int degree = static_cast<int>(g.neighbours(node).size());
      const auto next = a.next.empty() ? std::nullopt : g.find(a.next);
      out.targets.push_back(next ? neighbourIndex(g, node, *next) : degree);
      const double left = std::clamp(g.distance(node, goal) / start_distance, 0.0, 1.0);
      out.progress.push_back(
          std::min(policy.config.progress_classes - 1,
                   static_cast<int>(policy.config.progress_classes * (1.0 - left))));
    } else {
      out.targets.push_back(-1);
      out.progress.push_back(-1);
    }
    if (step == max_actions) break;
    const agent::Observation obs = marvalObservation(w, node, heading, step);
    const agent::Action a = agent.act(obs);
    if (a.stop) break;
    const int next = g.neighbours(node)[static_cast<std::size_t>(a.candidate)];
    heading = moveHeading(g, node, next, heading);
    node = next;
  }
  if (success) *success = g.distance(out.nodes.back(), goal) <= kSuccessRadiusM;
  return out;
}

MarvalBatchSampler::MarvalBatchSampler(const std::vector<MarvalTrajectory>& trajectories,
                                       int bucket_tokens)
    : bucket_of_(trajectories.size(), 0) {
  std::map<std::size_t, std::size_t> index;  // rounded length -> bucket
  for (std::size_t i = 0; i < trajectories.size(); ++i) {
    std::size_t key = 0;
    if (bucket_tokens > 0) {
      const std::size_t n = trajectories[i].tokens ? trajectories[i].tokens->size() : 0;
      const auto width = static_cast<std::size_t>(bucket_tokens);
      key = (n + width - 1) / width;
    }
    const auto [it, fresh] = index.emplace(key, buckets_.size());
    if (fresh) buckets_.emplace_back();
    bucket_of_[i] = it->second;
    buckets_[it->second].push_back(i);
  }
}

std::vector<std::size_t> MarvalBatchSampler::draw(int episodes, std::mt19937_64& rng) const {
  std::vector<std::size_t> out;
  if (bucket_of_.empty() || episodes <= 0) return out;
  out.push_back(random::uniformIndex(rng, bucket_of_.size()));
  // With bucket_tokens 0 the one bucket is every trajectory in order: a uniform draw, as before.
  const std::vector<std::size_t>& bucket = buckets_[bucket_of_[out.front()]];
  while (static_cast<int>(out.size()) < episodes)
    out.push_back(bucket[random::uniformIndex(rng, bucket.size())]);
  return out;
}

}  // namespace navbridge::bridge
