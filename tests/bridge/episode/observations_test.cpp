// View observations: direction bins, the built-in descriptor, ONNX encoders through OpenCV DNN
// (a tiny model written by the test itself), the observer's views and candidates, and rendering
// hooked into an episode.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numeric>

#include "agent/directions.h"
#include "bridge/episode/observations.h"
#include "bridge/episode/runner.h"
#include "bridge/graph/episodes.h"
#include "bridge/world/world.h"
#include "sim/core/angles.h"
#include "sim/core/error.h"
#include "tests/common/input_error.h"
#include "tests/common/temp_dir_test.h"
#include "tests/common/test_data.h"

namespace navbridge::bridge {
namespace {

using navbridge::testing::inputErrorOf;
using ::testing::HasSubstr;

// --- A minimal ONNX model, protobuf-encoded by hand: y = GlobalAveragePool(x), x 1x3xSxS. ---

std::string varint(std::uint64_t v) {
  std::string out;
  while (v >= 0x80) {
    out.push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<char>(v));
  return out;
}
std::string fieldVarint(int field, std::uint64_t v) {
  return varint(static_cast<std::uint64_t>(field) << 3) + varint(v);
}
std::string fieldBytes(int field, const std::string& bytes) {
  return varint((static_cast<std::uint64_t>(field) << 3) | 2) + varint(bytes.size()) + bytes;
}
std::string tensorValue(const std::string& name, const std::vector<int>& dims) {
  std::string shape;
  for (int d : dims) shape += fieldBytes(1, fieldVarint(1, static_cast<std::uint64_t>(d)));
  const std::string tensor = fieldVarint(1, 1 /* FLOAT */) + fieldBytes(2, shape);
  return fieldBytes(1, name) + fieldBytes(2, fieldBytes(1, tensor));
}
std::string averagePoolModel(int size) {
  const std::string node = fieldBytes(1, "x") + fieldBytes(2, "y") + fieldBytes(3, "pool") +
                           fieldBytes(4, "GlobalAveragePool");
  const std::string graph = fieldBytes(1, node) + fieldBytes(2, "g") +
                            fieldBytes(11, tensorValue("x", {1, 3, size, size})) +
                            fieldBytes(12, tensorValue("y", {1, 3, 1, 1}));
  return fieldVarint(1, 7) + fieldBytes(2, "navbridge-test") + fieldBytes(7, graph) +
         fieldBytes(8, fieldBytes(1, "") + fieldVarint(2, 13));
}

sim::ViewImage constantView(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  sim::ViewImage v;
  v.width = w;
  v.height = h;
  for (int i = 0; i < w * h; ++i) {
    v.rgb.insert(v.rgb.end(), {r, g, b});
  }
  v.depth_m.assign(static_cast<std::size_t>(w * h), 0.0f);
  v.object_id.assign(static_cast<std::size_t>(w * h), sim::kNoHit);
  return v;
}

TEST(DirectionBins, MatterportDiscretisation) {
  EXPECT_EQ(agent::directionBin(0.0, 0.0), 12);
  EXPECT_EQ(agent::directionBin(degToRad(30.0), 0.0), 13);
  EXPECT_EQ(agent::directionBin(degToRad(44.0), 0.0), 13);
  EXPECT_EQ(agent::directionBin(degToRad(46.0), 0.0), 14);
  EXPECT_EQ(agent::directionBin(degToRad(350.0), 0.0), 12);  // rounds to 360 = step 0
  EXPECT_EQ(agent::directionBin(degToRad(-10.0), 0.0), 12);  // relative headings wrap
  EXPECT_EQ(agent::directionBin(degToRad(-30.0), 0.0), 23);
  EXPECT_EQ(agent::directionBin(degToRad(330.0), degToRad(-30.0)), 11);
  EXPECT_EQ(agent::directionBin(degToRad(90.0), degToRad(16.0)), 27);
  EXPECT_EQ(agent::directionBin(degToRad(90.0), degToRad(14.0)), 15);
  EXPECT_EQ(agent::directionBin(0.0, degToRad(-16.0)), 0);
  EXPECT_EQ(agent::kDirectionBins, 37);
  EXPECT_EQ(agent::kStopDirectionBin, 36);
  // Every view's direction falls in its own bin.
  for (int k = 0; k < 36; ++k) {
    EXPECT_EQ(agent::directionBin(sim::panoramaViewHeading(k, 0.0), sim::panoramaViewElevation(k)),
              k);
  }
}

TEST(ViewDirection, AbsoluteAndRelative) {
  agent::View v;
  setViewDirection(14, degToRad(75.0), 0.0, v);  // heading 60, horizon
  EXPECT_NEAR(v.heading_rad, degToRad(60.0), 1e-12);
  EXPECT_NEAR(v.rel_heading_rad, degToRad(-15.0), 1e-12);
  EXPECT_EQ(v.direction_bin, 14);
  EXPECT_EQ(v.rel_direction_bin, 12);  // -15 deg = 345 deg, halfway: rounds up to 360 = step 0
}

TEST(BuiltinDescriptor, HistogramsAndDepthStatistics) {
  sim::ViewImage v = constantView(4, 2, 255, 0, 100);
  // Left half at 1 m (structure), right half at 3 m (object 31), one pixel without a hit.
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 4; ++x) {
      const std::size_t i = static_cast<std::size_t>(y * 4 + x);
      v.depth_m[i] = x < 2 ? 1.0f : 3.0f;
      v.object_id[i] = x < 2 ? -1 : 31;
    }
  }
  v.depth_m[7] = 0.0f;
  v.object_id[7] = sim::kNoHit;
  std::vector<float> f(kBuiltinFeatureSize);
  builtinDescriptor(v, f.data());
  EXPECT_FLOAT_EQ(f[3 * 16 + 0 * 4 + 1], 1.0f);  // (255, 0, 100) -> levels (3, 0, 1)
  EXPECT_FLOAT_EQ(std::accumulate(f.begin(), f.begin() + 64, 0.0f), 1.0f);
  EXPECT_FLOAT_EQ(f[64], 1.0f / 8);            // nothing hit
  EXPECT_FLOAT_EQ(f[65], 4.0f / 8);            // structure
  EXPECT_FLOAT_EQ(f[66 + 31 % 30], 3.0f / 8);  // object 31
  EXPECT_FLOAT_EQ(f[96], 13.0f / 7);           // mean over hits
  EXPECT_FLOAT_EQ(f[98], 1.0f);
  EXPECT_FLOAT_EQ(f[99], 3.0f);
  EXPECT_FLOAT_EQ(f[100], 7.0f / 8);
  EXPECT_FLOAT_EQ(f[104 + 2], 4.0f / 8);  // 1 m -> bin 2 (0.5 m bins)
  EXPECT_FLOAT_EQ(f[104 + 6], 3.0f / 8);  // 3 m -> bin 6
}

class OnnxFeatures : public navbridge::testing::TempDirTest {};

TEST_F(OnnxFeatures, LoadsAModelAndEncodesNormalisedRgb) {
  const std::string model = path("pool.onnx");
  std::ofstream(model, std::ios::binary) << averagePoolModel(16);
  auto fx = makeFeatureExtractor("onnx:" + model, "--features", 16);
  ASSERT_EQ(fx->size(), 3);
  EXPECT_EQ(fx->channels(), sim::kRgb);
  EXPECT_EQ(fx->name(), "onnx:" + model);
  const sim::ViewImage v = constantView(40, 30, 200, 100, 50);  // resized to 16 x 16
  std::vector<float> f(3);
  fx->encode(v, f.data());
  EXPECT_NEAR(f[0], (200 / 255.0 - 0.485) / 0.229, 1e-4);
  EXPECT_NEAR(f[1], (100 / 255.0 - 0.456) / 0.224, 1e-4);
  EXPECT_NEAR(f[2], (50 / 255.0 - 0.406) / 0.225, 1e-4);
}

TEST_F(OnnxFeatures, BadSpecsAndFilesAreInputErrors) {
  EXPECT_THAT(inputErrorOf([] { makeFeatureExtractor("clip"); }),
              HasSubstr("--features: expected builtin, semantic or onnx:PATH, got 'clip'"));
  EXPECT_THAT(inputErrorOf([&] { makeFeatureExtractor("onnx:" + path("absent.onnx")); }),
              HasSubstr("absent.onnx: ONNX model not found"));
  std::ofstream(path("junk.onnx")) << "not a model";
  EXPECT_THAT(inputErrorOf([&] { makeFeatureExtractor("onnx:" + path("junk.onnx")); }),
              HasSubstr("junk.onnx: cannot load the ONNX model"));
}

// The bundled house with rendering: observer output and the hook in the episode runner.
class HouseObservations : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    world_ = new World(loadWorld(navbridge::testing::sourceDir() + "/worlds/house0001"));
  }
  static void TearDownTestSuite() {
    delete world_;
    world_ = nullptr;
  }
  static ObservationConfig config() {
    ObservationConfig c;
    c.render.width = c.render.height = 48;
    return c;
  }
  static World* world_;
};
World* HouseObservations::world_ = nullptr;

// A pure yaw leaves the world-fixed views and the candidates' views unchanged and shifts every
// relative heading by the yaw (and the relative bins by one step for 30 degrees).
TEST_F(HouseObservations, YawShiftsOnlyRelativeDirections) {
  ViewObserver observer(*world_->scene, config());
  const Eigen::Vector3d p_WC = world_->graph->position(0);
  agent::Observation a, b;
  a.heading_rad = degToRad(10.0);
  b.heading_rad = degToRad(40.0);
  for (agent::Observation* o : {&a, &b}) {
    o->candidates.resize(2);
    o->candidates[0].heading_rad = degToRad(100.0);
    o->candidates[1].heading_rad = degToRad(250.0);
    observer.observe(p_WC, *o);
  }
  ASSERT_EQ(a.views.size(), 36u);
  for (int k = 0; k < 36; ++k) {
    const agent::View& va = a.views[static_cast<std::size_t>(k)];
    const agent::View& vb = b.views[static_cast<std::size_t>(k)];
    ASSERT_EQ(va.feature.size(), static_cast<std::size_t>(kBuiltinFeatureSize));
    EXPECT_EQ(va.feature, vb.feature) << k;
    EXPECT_EQ(va.view_index, k);
    EXPECT_EQ(va.direction_bin, k);
    EXPECT_NEAR(wrapPi(va.rel_heading_rad - vb.rel_heading_rad), degToRad(30.0), 1e-12);
    EXPECT_EQ(vb.rel_direction_bin, 12 * (k / 12) + (va.rel_direction_bin % 12 + 11) % 12) << k;
  }
  EXPECT_EQ(a.candidates[0].feature, b.candidates[0].feature);
  EXPECT_NE(a.candidates[0].feature, a.candidates[1].feature);
  // The candidate at heading 100 looks like the panorama's view at heading 90 more than like the
  // view at 270.
  auto dist = [](const std::vector<float>& x, const std::vector<float>& y) {
    double s = 0;
    for (std::size_t i = 0; i < x.size(); ++i) s += std::abs(x[i] - y[i]);
    return s;
  };
  EXPECT_LT(dist(a.candidates[0].feature, a.views[15].feature),
            dist(a.candidates[0].feature, a.views[21].feature));
}

TEST_F(HouseObservations, PerViewAndCubeMapObserversGiveCloseFeatures) {
  ObservationConfig per_view = config();
  per_view.render.panorama = sim::PanoramaMethod::kPerView;
  ViewObserver a(*world_->scene, config()), b(*world_->scene, per_view);
  agent::Observation oa, ob;
  a.observe(world_->graph->position(1), oa);
  b.observe(world_->graph->position(1), ob);
  for (int k = 0; k < 36; ++k) {
    double colour = 0;
    for (int i = 0; i < 64; ++i) {
      colour +=
          std::abs(oa.views[static_cast<std::size_t>(k)].feature[static_cast<std::size_t>(i)] -
                   ob.views[static_cast<std::size_t>(k)].feature[static_cast<std::size_t>(i)]);
    }
    EXPECT_LT(colour, 0.15) << k;  // L1 distance of two histograms summing to 1
  }
}

// An agent that checks what it sees and walks two steps.
class LookingAgent : public agent::Agent {
 public:
  std::string name() const override { return "looking"; }
  void reset(const agent::EpisodeStart&) override { steps = 0; }
  agent::Action act(const agent::Observation& obs) override {
    views = obs.views.size();
    feature = obs.views.empty() ? 0 : obs.views[0].feature.size();
    candidate_feature = obs.candidates.empty() ? 0 : obs.candidates[0].feature.size();
    if (steps++ >= 2 || obs.candidates.empty()) return agent::Action::Stop();
    return agent::Action::MoveTo(0);
  }
  int steps = 0;
  std::size_t views = 0, feature = 0, candidate_feature = 0;
};

TEST_F(HouseObservations, EpisodesSeeRenderedViewsOnlyWhenRenderingIsOn) {
  const std::vector<Episode> episodes = loadEpisodes(world_->episodesPath("val_seen_r2r"));
  EmbodiedWorld ew;
  ew.name = world_->name();
  ew.graph = world_->graph.get();
  BridgeConfig off;
  off.mode = BridgeMode::kTeleport;
  BridgeConfig on = off;
  auto rendering = std::make_shared<ObservationRendering>(config());
  rendering->addScene(world_->name(), std::make_shared<const sim::Scene>(*world_->scene));
  on.rendering = rendering;
  LookingAgent agent;
  EpisodeRunner(ew, off).run(episodes.front(), agent, 1);
  EXPECT_EQ(agent.views, 0u);
  EXPECT_EQ(agent.candidate_feature, 0u);
  const EpisodeRecord rec = EpisodeRunner(ew, on).run(episodes.front(), agent, 1);
  EXPECT_EQ(agent.views, 36u);
  EXPECT_EQ(agent.feature, static_cast<std::size_t>(kBuiltinFeatureSize));
  EXPECT_EQ(agent.candidate_feature, static_cast<std::size_t>(kBuiltinFeatureSize));
  EXPECT_EQ(rec.actions.size(), 2u);
  // A scan without a scene is an input error, found when the runner is made.
  EmbodiedWorld other = ew;
  other.name = "elsewhere";
  EXPECT_THAT(inputErrorOf([&] { EpisodeRunner r(other, on); }),
              HasSubstr("no scene to render for scan elsewhere"));
}

}  // namespace
}  // namespace navbridge::bridge
