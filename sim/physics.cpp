#include "sim/physics.h"

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <string>

#include "sim/collision.h"
#include "sim/core/error.h"

namespace navbridge::sim {
namespace {

// Bullet heap allocations made by this thread (see installCountingAllocator).
thread_local std::uint64_t t_bullet_allocations = 0;

void* countingAlloc(std::size_t size) {
  ++t_bullet_allocations;
  return std::malloc(size);
}

void countingFree(void* memory) { std::free(memory); }

void installCountingAllocator() {
  static std::once_flag once;
  std::call_once(once, [] { btAlignedAllocSetCustom(countingAlloc, countingFree); });
}

Eigen::Vector3d toEigen(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

// The collision margin Bullet rounds the body's cylinder edges with (it lies inside the
// cylinder's dimensions, so the outer size stays exact). Small: it decides how sharply the
// bottom edge meets a ledge, and how closely Bullet agrees with the exact FCL cylinder.
double bodyMargin(double radius, double half_height) {
  return std::min(0.004, 0.1 * std::min(radius, half_height));
}

// The ground probes of one step: vertical segments from from_z down to to_z at fixed (x, y),
// tested against every scene triangle in their common bounding box (one hierarchy query for
// all probes instead of one ray cast each). For each probe it keeps the first (highest) hit.
class GroundProbeCallback : public btTriangleCallback {
 public:
  struct Hit {
    bool hit = false;
    double z = 0.0;
    btVector3 normal{0, 0, 1};  // facing up, toward the probe's start
  };

  GroundProbeCallback(const std::array<Eigen::Vector2d, kGroundProbeCount>& xy, double from_z,
                      double to_z)
      : xy_(xy), from_z_(from_z), to_z_(to_z) {}

  void processTriangle(btVector3* t, int /*part*/, int /*index*/) override {
    const double x0 = t[0].x(), y0 = t[0].y();
    const double e1x = t[1].x() - x0, e1y = t[1].y() - y0;
    const double e2x = t[2].x() - x0, e2y = t[2].y() - y0;
    const double det = e1x * e2y - e2x * e1y;  // twice the signed area seen from above
    const double scale = std::abs(e1x * e1x + e1y * e1y) + std::abs(e2x * e2x + e2y * e2y);
    if (!(std::abs(det) > 1e-12 * scale)) return;  // vertical or degenerate: no vertical hit
    const double inv = 1.0 / det;
    btVector3 n = (t[1] - t[0]).cross(t[2] - t[0]);
    if (n.z() < 0.0) n = -n;
    n.normalize();
    for (int i = 0; i < kGroundProbeCount; ++i) {
      const double px = xy_[i].x() - x0;
      const double py = xy_[i].y() - y0;
      const double u = (px * e2y - e2x * py) * inv;
      const double v = (e1x * py - px * e1y) * inv;
      // Inclusive, with a hair of slack, so that a probe on a shared edge is never lost.
      constexpr double kSlack = -1e-12;
      if (u < kSlack || v < kSlack || u + v > 1.0 - kSlack) continue;
      const double z = t[0].z() + u * (t[1].z() - t[0].z()) + v * (t[2].z() - t[0].z());
      if (z > from_z_ || z < to_z_) continue;
      Hit& h = hits[i];
      if (!h.hit || z > h.z) {
        h.hit = true;
        h.z = z;
        h.normal = n;
      }
    }
  }

  std::array<Hit, kGroundProbeCount> hits{};

 private:
  const std::array<Eigen::Vector2d, kGroundProbeCount>& xy_;
  double from_z_;
  double to_z_;
};

// Bullet's impulse solver with its scratch pools sized up front (they otherwise grow on the
// first steps that have that many contacts). One body against one static mesh makes at most
// one manifold of four points; the margins are generous.
class PresizedSolver : public btSequentialImpulseConstraintSolver {
 public:
  explicit PresizedSolver(int contacts) {
    m_tmpSolverBodyPool.reserve(8);
    m_tmpSolverContactConstraintPool.reserve(contacts);
    m_tmpSolverNonContactConstraintPool.reserve(8);
    m_tmpSolverContactFrictionConstraintPool.reserve(2 * contacts);
    m_tmpSolverContactRollingFrictionConstraintPool.reserve(2 * contacts);
    m_orderTmpConstraintPool.reserve(contacts);
    m_orderNonContactConstraintPool.reserve(8);
    m_orderFrictionConstraintPool.reserve(2 * contacts);
    m_tmpConstraintSizesPool.reserve(8);
  }
};

constexpr int kMaxTouchedObjects = 16;
constexpr int kMaxObstacleNormals = 16;

}  // namespace

const char* stepStatusName(StepStatus status) {
  switch (status) {
    case StepStatus::kOk:
      return "ok";
    case StepStatus::kStuck:
      return "stuck";
    case StepStatus::kOutOfWorld:
      return "out_of_world";
    case StepStatus::kNumericalFailure:
      return "numerical_failure";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------------------------
// PhysicsScene

struct PhysicsScene::Impl {
  std::vector<btScalar> vertices;  // x, y, z per vertex
  std::vector<int> indices;        // three per triangle
  std::vector<int> triangle_object;
  std::unique_ptr<btTriangleIndexVertexArray> mesh;
  std::unique_ptr<btBvhTriangleMeshShape> shape;  // null for an empty scene
  double floor_z_m = 0.0;
};

PhysicsScene::PhysicsScene(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  installCountingAllocator();
  NAVBRIDGE_CHECK(scene.triangle_object.size() == scene.triangles.size(),
                  "scene needs one object id per triangle");
  Impl& s = *impl_;
  s.triangle_object = scene.triangle_object;
  s.vertices.reserve(3 * scene.vertices.size());
  double floor_z = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3f& v : scene.vertices) {
    for (int k = 0; k < 3; ++k) s.vertices.push_back(static_cast<btScalar>(v[k]));
    floor_z = std::min(floor_z, static_cast<double>(v.z()));
  }
  s.floor_z_m = std::isfinite(floor_z) ? floor_z : 0.0;
  s.indices.reserve(3 * scene.triangles.size());
  for (const Eigen::Vector3i& t : scene.triangles) {
    NAVBRIDGE_CHECK(t.minCoeff() >= 0 && t.maxCoeff() < static_cast<int>(scene.vertices.size()),
                    "triangle vertex index out of range");
    for (int k = 0; k < 3; ++k) s.indices.push_back(t[k]);
  }
  if (scene.triangles.empty()) return;
  btIndexedMesh part;
  part.m_numTriangles = static_cast<int>(scene.triangles.size());
  part.m_triangleIndexBase = reinterpret_cast<const unsigned char*>(s.indices.data());
  part.m_triangleIndexStride = 3 * static_cast<int>(sizeof(int));
  part.m_numVertices = static_cast<int>(scene.vertices.size());
  part.m_vertexBase = reinterpret_cast<const unsigned char*>(s.vertices.data());
  part.m_vertexStride = 3 * static_cast<int>(sizeof(btScalar));
  part.m_indexType = PHY_INTEGER;
  part.m_vertexType = PHY_DOUBLE;
  s.mesh = std::make_unique<btTriangleIndexVertexArray>();
  s.mesh->addIndexedMesh(part, PHY_INTEGER);
  s.shape = std::make_unique<btBvhTriangleMeshShape>(s.mesh.get(), true, true);
}

PhysicsScene::~PhysicsScene() = default;

std::size_t PhysicsScene::triangleCount() const { return impl_->triangle_object.size(); }

int PhysicsScene::objectIdOfTriangle(int index) const {
  NAVBRIDGE_CHECK(index >= 0 && index < static_cast<int>(impl_->triangle_object.size()),
                  "triangle index out of range");
  return impl_->triangle_object[static_cast<std::size_t>(index)];
}

double PhysicsScene::floorOfWorldZ() const { return impl_->floor_z_m; }

std::size_t PhysicsScene::memoryBytes() const {
  std::size_t bytes = impl_->vertices.capacity() * sizeof(btScalar) +
                      impl_->indices.capacity() * sizeof(int) +
                      impl_->triangle_object.capacity() * sizeof(int);
  if (impl_->shape) {
    btOptimizedBvh* bvh = impl_->shape->getOptimizedBvh();
    if (bvh != nullptr) {
      bytes += static_cast<std::size_t>(bvh->getQuantizedNodeArray().capacity()) *
                   sizeof(btQuantizedBvhNode) +
               static_cast<std::size_t>(bvh->getSubtreeInfoArray().capacity()) *
                   sizeof(btBvhSubtreeInfo);
    }
  }
  return bytes;
}

// ---------------------------------------------------------------------------------------------
// PhysicsWorld

struct PhysicsWorld::Impl {
  Impl(const PhysicsScene::Impl& s, const BodySpec& b, const PhysicsConfig& c)
      : scene(s), body(b), config(c) {}

  ~Impl() { teardown(); }

  const PhysicsScene::Impl& scene;
  const BodySpec body;
  const PhysicsConfig config;

  // Body geometry: the cylinder's centre sits centre_z_m above the body origin.
  double bottom_m = 0.0;
  double half_height_m = 0.0;
  double centre_z_m = 0.0;
  double min_walkable_normal_z = 0.0;
  std::array<Eigen::Vector2d, kGroundProbeCount> probes{};

  // Built once per world.
  std::unique_ptr<btDefaultCollisionConfiguration> collision_config;
  std::unique_ptr<btCylinderShapeZ> body_shape;
  std::unique_ptr<btBoxShape> warmup_shape;
  std::unique_ptr<btCollisionObject> probe_object;

  // Rebuilt by reset().
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::unique_ptr<btDiscreteDynamicsWorld> world;
  std::unique_ptr<btCollisionObject> scene_object;
  std::unique_ptr<btRigidBody> rigid_body;

  // Episode state.
  BodyState state;
  PhysicsDiagnostics diagnostics;
  std::vector<ContactEvent> events;
  bool failed = false;

  struct Touch {
    int object_id = -1;
    int triangle_index = -1;
    Eigen::Vector3d p_sum = Eigen::Vector3d::Zero();
    Eigen::Vector3d n_sum = Eigen::Vector3d::Zero();
    int points = 0;
    double impulse = 0.0;
  };
  std::array<Touch, kMaxTouchedObjects> touches{};
  int touch_count = 0;
  std::array<int, kMaxTouchedObjects> previous_objects{};
  int previous_count = 0;
  // Horizontal unit normals (scene toward body) of the steep contacts of the last step.
  std::array<Eigen::Vector2d, kMaxObstacleNormals> obstacle_normals{};
  int obstacle_count = 0;

  // Wheel-speed setpoints of the drive (body frame) and its turn rate (clockwise positive).
  double drive_forward_mps = 0.0;
  double drive_lateral_mps = 0.0;
  double drive_rate_radps = 0.0;
  // The body's heading and turn rate (navbridge convention), integrated here.
  double heading_rad = 0.0;
  double heading_rate_radps = 0.0;

  bool stuck_waiting = false;
  Eigen::Vector3d stuck_anchor = Eigen::Vector3d::Zero();
  double stuck_anchor_time_s = 0.0;

  struct Ground {
    bool walkable = false;   // some probe hit walkable ground
    double z_m = 0.0;        // the highest walkable hit
    bool steep = false;      // some probe hit steep ground
    double steep_z_m = 0.0;  // the highest steep hit
    std::array<Eigen::Vector2d, kGroundProbeCount> steep_normals{};
    int steep_count = 0;
  };

  void teardown() {
    if (world) {
      if (rigid_body) world->removeRigidBody(rigid_body.get());
      if (scene_object) world->removeCollisionObject(scene_object.get());
    }
    world.reset();
    rigid_body.reset();
    scene_object.reset();
    solver.reset();
    broadphase.reset();
    dispatcher.reset();
  }

  // The Bullet body never rotates: its cylinder is symmetric about the vertical axis, so the
  // heading is ours to integrate (exactly, without quaternion round-off), and its bounding box
  // in the scene stays tight (a rotated box would be up to 2x larger).
  btTransform centreTransform(const Eigen::Vector3d& p_WB) const {
    btTransform X;
    X.setIdentity();
    X.setOrigin(btVector3(p_WB.x(), p_WB.y(), p_WB.z() + centre_z_m));
    return X;
  }

  void build() {
    bottom_m = bodyBottomHeight(body);
    NAVBRIDGE_CHECK(body.radius_m > 0.0 && body.height_m > bottom_m && body.mass_kg > 0.0,
                    "invalid body spec '" + body.name + "' (see validateBodySpec)");
    NAVBRIDGE_CHECK(config.dt_s > 0.0 && config.ride_time_constant_s > 0.0,
                    "physics time step and ride time constant must be positive");
    half_height_m = 0.5 * (body.height_m - bottom_m);
    centre_z_m = 0.5 * (body.height_m + bottom_m);
    min_walkable_normal_z = std::cos(body.max_slope_rad);
    probes = groundProbeOffsets(body);

    btDefaultCollisionConstructionInfo info;
    info.m_defaultMaxPersistentManifoldPoolSize = 32;
    info.m_defaultMaxCollisionAlgorithmPoolSize = 64;
    collision_config = std::make_unique<btDefaultCollisionConfiguration>(info);
    body_shape =
        std::make_unique<btCylinderShapeZ>(btVector3(body.radius_m, body.radius_m, half_height_m));
    body_shape->setMargin(bodyMargin(body.radius_m, half_height_m));
    warmup_shape =
        std::make_unique<btBoxShape>(btVector3(body.radius_m, body.radius_m, half_height_m));
    probe_object = std::make_unique<btCollisionObject>();
    probe_object->setCollisionShape(body_shape.get());
    events.reserve(config.max_contact_events);
  }

  void createWorld(const btTransform& X_start) {
    teardown();
    dispatcher = std::make_unique<btCollisionDispatcher>(collision_config.get());
    broadphase = std::make_unique<btDbvtBroadphase>();
    // The broadphase trees' traversal stacks grow the first time the body leaves its fattened
    // bounding box; size them now.
    for (btDbvt& tree : broadphase->m_sets) tree.m_stkStack.reserve(4 * btDbvt::DOUBLE_STACKSIZE);
    solver = std::make_unique<PresizedSolver>(64);
    world = std::make_unique<btDiscreteDynamicsWorld>(dispatcher.get(), broadphase.get(),
                                                      solver.get(), collision_config.get());
    world->setGravity(btVector3(0, 0, -config.gravity_mps2));
    world->setForceUpdateAllAabbs(false);
    if (scene.shape) {
      scene_object = std::make_unique<btCollisionObject>();
      scene_object->setCollisionShape(scene.shape.get());
      scene_object->setCollisionFlags(btCollisionObject::CF_STATIC_OBJECT);
      scene_object->setFriction(config.friction);
      scene_object->setRestitution(0.0);
      scene_object->setActivationState(ISLAND_SLEEPING);
      world->addCollisionObject(scene_object.get(), btBroadphaseProxy::StaticFilter,
                                btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
    }
    btVector3 inertia(0, 0, 0);
    body_shape->calculateLocalInertia(body.mass_kg, inertia);
    btRigidBody::btRigidBodyConstructionInfo rb(body.mass_kg, nullptr, body_shape.get(), inertia);
    rb.m_startWorldTransform = X_start;
    rb.m_friction = config.friction;
    rb.m_restitution = 0.0;
    rb.m_linearDamping = 0.0;
    rb.m_angularDamping = 0.0;
    rigid_body = std::make_unique<btRigidBody>(rb);
    rigid_body->setAngularFactor(btVector3(0, 0, 0));
    rigid_body->setActivationState(DISABLE_DEACTIVATION);
    rigid_body->setSleepingThresholds(0.0, 0.0);
    world->addRigidBody(rigid_body.get());
  }

  // Grows every Bullet buffer a contact needs (pair cache, manifold, solver pools, island
  // arrays) by pressing the body against a temporary box for a few steps, so that step() does
  // not allocate. The caller restores the start state afterwards.
  void warmUp(const btTransform& X_start) {
    btCollisionObject box;
    box.setCollisionShape(warmup_shape.get());
    btTransform X_box = X_start;
    const double overlap = 0.1 * body.radius_m;
    X_box.setOrigin(X_start.getOrigin() + btVector3(2.0 * body.radius_m - overlap, 0, 0));
    box.setWorldTransform(X_box);
    box.setCollisionFlags(btCollisionObject::CF_STATIC_OBJECT);
    world->addCollisionObject(&box, btBroadphaseProxy::StaticFilter,
                              btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
    for (int i = 0; i < 8; ++i) {
      rigid_body->setLinearVelocity(btVector3(body.max_linear_velocity_mps, 0, 0));
      world->stepSimulation(config.dt_s, 0, config.dt_s);
    }
    world->removeCollisionObject(&box);
    world->getBroadphase()->getOverlappingPairCache()->cleanProxyFromPairs(
        rigid_body->getBroadphaseHandle(), dispatcher.get());
    solver->reset();
  }

  void reset(const PlanarPose& start) {
    NAVBRIDGE_CHECK(std::isfinite(start.x_m) && std::isfinite(start.y_m) &&
                        std::isfinite(start.z_m) && std::isfinite(start.heading_rad),
                    "start pose must be finite");
    const btTransform X_start = centreTransform(start.p_WB());
    createWorld(X_start);
    warmUp(X_start);
    rigid_body->setWorldTransform(X_start);
    rigid_body->setInterpolationWorldTransform(X_start);
    rigid_body->setLinearVelocity(btVector3(0, 0, 0));
    rigid_body->setAngularVelocity(btVector3(0, 0, 0));
    rigid_body->setInterpolationLinearVelocity(btVector3(0, 0, 0));
    rigid_body->setInterpolationAngularVelocity(btVector3(0, 0, 0));
    rigid_body->clearForces();
    world->updateSingleAabb(rigid_body.get());
    heading_rad = wrapTwoPi(start.heading_rad);
    heading_rate_radps = 0.0;

    state = BodyState();
    diagnostics = PhysicsDiagnostics();
    events.clear();
    failed = false;
    touch_count = 0;
    previous_count = 0;
    obstacle_count = 0;
    stuck_waiting = false;
    drive_forward_mps = 0.0;
    drive_lateral_mps = 0.0;
    drive_rate_radps = 0.0;
    readState();
  }

  Ground probeGround(const Eigen::Vector3d& p_WB, double vz) const {
    Ground g;
    if (!scene.shape) return g;
    const double from_z = p_WB.z() + bottom_m;
    const double to_z = p_WB.z() - config.ground_snap_m - std::max(0.0, -vz) * config.dt_s - 0.01;
    std::array<Eigen::Vector2d, kGroundProbeCount> xy;
    for (int i = 0; i < kGroundProbeCount; ++i) xy[i] = probes[i] + p_WB.head<2>();
    const double ring = kGroundProbeRingFraction * body.radius_m + 1e-6;
    GroundProbeCallback callback(xy, from_z, to_z);
    scene.shape->processAllTriangles(&callback, btVector3(p_WB.x() - ring, p_WB.y() - ring, to_z),
                                     btVector3(p_WB.x() + ring, p_WB.y() + ring, from_z));
    for (const GroundProbeCallback::Hit& hit : callback.hits) {
      if (!hit.hit) continue;
      const btVector3& n = hit.normal;
      if (n.z() >= min_walkable_normal_z) {
        if (!g.walkable || hit.z > g.z_m) g.z_m = hit.z;
        g.walkable = true;
      } else {
        if (!g.steep || hit.z > g.steep_z_m) g.steep_z_m = hit.z;
        g.steep = true;
        const Eigen::Vector2d n_h(n.x(), n.y());
        if (n_h.norm() > 1e-6) g.steep_normals[g.steep_count++] = n_h.normalized();
      }
    }
    return g;
  }

  // Removes from `v` (horizontal, W) the parts pointing into the given horizontal normals.
  template <std::size_t N>
  void projectAgainst(Eigen::Vector2d& v, const std::array<Eigen::Vector2d, N>& normals,
                      int count) const {
    for (int pass = 0; pass < 3; ++pass) {
      bool changed = false;
      for (int i = 0; i < count; ++i) {
        const double into = v.dot(normals[i]);
        if (into >= 0.0) continue;
        changed = true;
        if (!config.allow_sliding) {
          v.setZero();
          return;
        }
        v -= into * normals[i];
      }
      if (!changed) return;
    }
    // Still pushing into some obstacle after three passes: a corner; stop.
    for (int i = 0; i < count; ++i) {
      if (v.dot(normals[i]) < -1e-12) {
        v.setZero();
        return;
      }
    }
  }

  void collectContacts() {
    touch_count = 0;
    obstacle_count = 0;
    bool in_contact = false;
    const int manifolds = dispatcher->getNumManifolds();
    for (int i = 0; i < manifolds; ++i) {
      const btPersistentManifold* m = dispatcher->getManifoldByIndexInternal(i);
      const bool body_is_a = m->getBody0() == rigid_body.get();
      if (!body_is_a && m->getBody1() != rigid_body.get()) continue;
      const btCollisionObject* other = body_is_a ? m->getBody1() : m->getBody0();
      if (other != scene_object.get()) continue;
      for (int j = 0; j < m->getNumContacts(); ++j) {
        const btManifoldPoint& pt = m->getContactPoint(j);
        if (pt.getDistance() > config.touch_distance_m && !(pt.getAppliedImpulse() > 0.0)) {
          continue;
        }
        in_contact = true;
        const Eigen::Vector3d n = toEigen(body_is_a ? pt.m_normalWorldOnB : -pt.m_normalWorldOnB);
        const Eigen::Vector3d p =
            toEigen(body_is_a ? pt.getPositionWorldOnB() : pt.getPositionWorldOnA());
        const int tri = body_is_a ? pt.m_index1 : pt.m_index0;
        const bool tri_valid = tri >= 0 && tri < static_cast<int>(scene.triangle_object.size());
        const int object = tri_valid ? scene.triangle_object[static_cast<std::size_t>(tri)] : -1;
        int slot = -1;
        for (int k = 0; k < touch_count; ++k) {
          if (touches[k].object_id == object) slot = k;
        }
        if (slot < 0 && touch_count < kMaxTouchedObjects) {
          slot = touch_count++;
          touches[slot] = Touch();
          touches[slot].object_id = object;
          touches[slot].triangle_index = tri_valid ? tri : -1;
        }
        if (slot >= 0) {
          touches[slot].p_sum += p;
          touches[slot].n_sum += n;
          touches[slot].points += 1;
          touches[slot].impulse += pt.getAppliedImpulse();
        }
        if (n.z() < min_walkable_normal_z && obstacle_count < kMaxObstacleNormals) {
          const Eigen::Vector2d n_h(n.x(), n.y());
          if (n_h.norm() > 1e-6) obstacle_normals[obstacle_count++] = n_h.normalized();
        }
      }
    }
    state.in_contact = in_contact;
    for (int k = 0; k < touch_count; ++k) {
      bool before = false;
      for (int q = 0; q < previous_count; ++q)
        before = before || previous_objects[q] == touches[k].object_id;
      if (before) continue;
      if (events.size() >= config.max_contact_events) {
        ++diagnostics.contact_events_dropped;
        continue;
      }
      ContactEvent e;
      e.time_s = state.time_s;
      e.p_W = touches[k].p_sum / touches[k].points;
      const double n_norm = touches[k].n_sum.norm();
      e.n_W = n_norm > 0.0 ? Eigen::Vector3d(touches[k].n_sum / n_norm) : Eigen::Vector3d::Zero();
      e.object_id = touches[k].object_id;
      e.triangle_index = touches[k].triangle_index;
      e.impulse_Ns = touches[k].impulse;
      events.push_back(e);
    }
    previous_count = touch_count;
    for (int k = 0; k < touch_count; ++k) previous_objects[k] = touches[k].object_id;
  }

  void readState() {
    const btVector3 c = rigid_body->getWorldTransform().getOrigin();
    state.pose.x_m = c.x();
    state.pose.y_m = c.y();
    state.pose.z_m = c.z() - centre_z_m;
    state.pose.heading_rad = heading_rad;
    state.X_WB = toIsometry(state.pose);
    state.v_W_mps = toEigen(rigid_body->getLinearVelocity());
    state.heading_rate_radps = heading_rate_radps;
  }

  StepStatus step(const VelocityCommand& cmd) {
    NAVBRIDGE_CHECK(std::isfinite(cmd.forward_mps) && std::isfinite(cmd.lateral_mps) &&
                        std::isfinite(cmd.heading_rate_radps),
                    "velocity command must be finite");
    NAVBRIDGE_CHECK(body.drive == DriveType::kHolonomic || cmd.lateral_mps == 0.0,
                    "a differential drive takes no lateral velocity (body '" + body.name + "')");
    if (failed) return StepStatus::kNumericalFailure;
    const std::uint64_t allocations_before = t_bullet_allocations;
    const double dt = config.dt_s;

    const Eigen::Vector3d p_WB = state.pose.p_WB();
    const btVector3 v_bt = rigid_body->getLinearVelocity();
    const Ground ground = probeGround(p_WB, v_bt.z());
    const bool grounded = ground.walkable && p_WB.z() - ground.z_m <= config.ground_snap_m;
    const bool steep =
        !grounded && ground.steep && p_WB.z() - ground.steep_z_m <= config.ground_snap_m;

    // The drive's wheel-speed setpoints follow the command within the acceleration limits,
    // whatever the body does: against an obstacle the wheels keep turning (and slip).
    {
      double cf = cmd.forward_mps;
      double cl = cmd.lateral_mps;
      const double speed = std::hypot(cf, cl);
      if (speed > body.max_linear_velocity_mps) {
        cf *= body.max_linear_velocity_mps / speed;
        cl *= body.max_linear_velocity_mps / speed;
      }
      const double dv_max = body.max_linear_acceleration_mps2 * dt;
      Eigen::Vector2d dv(cf - drive_forward_mps, cl - drive_lateral_mps);
      if (dv.norm() > dv_max) dv *= dv_max / dv.norm();
      drive_forward_mps += dv.x();
      drive_lateral_mps += dv.y();
      const double rate_max = body.max_angular_velocity_radps;
      const double rate_cmd = std::clamp(cmd.heading_rate_radps, -rate_max, rate_max);
      const double dr_max = body.max_angular_acceleration_radps2 * dt;
      drive_rate_radps += std::clamp(rate_cmd - drive_rate_radps, -dr_max, dr_max);
    }

    if (grounded || steep) {
      const double h = state.pose.heading_rad;
      const Eigen::Vector2d forward(std::sin(h), std::cos(h));
      const Eigen::Vector2d right(std::cos(h), -std::sin(h));
      const double vf = drive_forward_mps;
      const double vl = drive_lateral_mps;
      Eigen::Vector2d v_des = vf * forward + vl * right;
      // Obstacles: the steep contacts of the last step and, on steep ground, its downhill
      // directions (the drive may not push uphill).
      std::array<Eigen::Vector2d, kMaxObstacleNormals + kGroundProbeCount> blocking;
      int blocking_count = 0;
      for (int i = 0; i < obstacle_count; ++i) blocking[blocking_count++] = obstacle_normals[i];
      if (steep) {
        for (int i = 0; i < ground.steep_count; ++i) {
          blocking[blocking_count++] = ground.steep_normals[i];
        }
      }
      projectAgainst(v_des, blocking, blocking_count);

      heading_rate_radps = drive_rate_radps;

      const double support_z = grounded ? ground.z_m : ground.steep_z_m;
      const double vz =
          std::min((support_z - p_WB.z()) / config.ride_time_constant_s, config.max_ride_speed_mps);
      rigid_body->setGravity(btVector3(0, 0, 0));
      rigid_body->setLinearVelocity(btVector3(v_des.x(), v_des.y(), vz));
      state.support_z_m = support_z;
    } else {
      rigid_body->setGravity(btVector3(0, 0, -config.gravity_mps2));
    }
    state.grounded = grounded;
    state.on_steep_ground = steep;

    world->stepSimulation(dt, 0, dt);
    // Supported, the body turns at the drive's rate; airborne it keeps its last rate.
    heading_rad = wrapTwoPi(heading_rad + heading_rate_radps * dt);
    state.step_count += 1;
    state.time_s = static_cast<double>(state.step_count) * dt;
    diagnostics.steps += 1;
    collectContacts();
    readState();
    diagnostics.bullet_allocations_in_step += t_bullet_allocations - allocations_before;

    if (!state.X_WB.matrix().allFinite() || !state.v_W_mps.allFinite()) {
      failed = true;
      return StepStatus::kNumericalFailure;
    }
    if (state.pose.z_m < scene.floor_z_m - 1.0) return StepStatus::kOutOfWorld;

    const Eigen::Vector3d p_now = state.pose.p_WB();
    const bool commanded =
        std::hypot(cmd.forward_mps, cmd.lateral_mps) >= config.stuck_min_command_mps;
    if (!commanded) {
      stuck_waiting = false;
      state.stuck = false;
    } else if (!stuck_waiting || (p_now - stuck_anchor).norm() > config.stuck_distance_m) {
      stuck_waiting = true;
      stuck_anchor = p_now;
      stuck_anchor_time_s = state.time_s;
      state.stuck = false;
    } else if (state.time_s - stuck_anchor_time_s >= config.stuck_time_s - 0.5 * dt) {
      state.stuck = true;
    }
    return state.stuck ? StepStatus::kStuck : StepStatus::kOk;
  }

  BulletContactTest contactTest(const Eigen::Isometry3d& X_WB) {
    NAVBRIDGE_CHECK(X_WB.translation().allFinite(), "contact test pose must be finite");
    BulletContactTest out;
    if (!scene_object) return out;
    probe_object->setWorldTransform(centreTransform(X_WB.translation()));

    struct Callback : btCollisionWorld::ContactResultCallback {
      const btCollisionObject* scene_object = nullptr;
      const std::vector<int>* triangle_object = nullptr;
      BulletContactTest* out = nullptr;
      bool needsCollision(btBroadphaseProxy* proxy) const override {
        return proxy->m_clientObject == scene_object;
      }
      btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper* w0,
                               int /*part0*/, int index0, const btCollisionObjectWrapper* /*w1*/,
                               int /*part1*/, int index1) override {
        const double depth = -cp.getDistance();
        if (!(depth > 0.0)) return 0;
        const int tri = w0->getCollisionObject() == scene_object ? index0 : index1;
        if (!out->colliding || depth > out->penetration_m) {
          out->penetration_m = depth;
          const bool valid = tri >= 0 && tri < static_cast<int>(triangle_object->size());
          out->triangle_index = valid ? tri : -1;
          out->object_id = valid ? (*triangle_object)[static_cast<std::size_t>(tri)] : -1;
        }
        out->colliding = true;
        return 0;
      }
    } callback;
    callback.scene_object = scene_object.get();
    callback.triangle_object = &scene.triangle_object;
    callback.out = &out;
    world->contactTest(probe_object.get(), callback);
    return out;
  }
};

PhysicsWorld::PhysicsWorld(const PhysicsScene& scene, const BodySpec& body,
                           const PhysicsConfig& config)
    : impl_(std::make_unique<Impl>(*scene.impl_, body, config)) {
  impl_->build();
  impl_->reset(PlanarPose{});
}

PhysicsWorld::~PhysicsWorld() = default;

void PhysicsWorld::reset(const PlanarPose& start) { impl_->reset(start); }

StepStatus PhysicsWorld::step(const VelocityCommand& command) { return impl_->step(command); }

const BodyState& PhysicsWorld::state() const { return impl_->state; }

const std::vector<ContactEvent>& PhysicsWorld::contactEvents() const { return impl_->events; }

const PhysicsDiagnostics& PhysicsWorld::diagnostics() const { return impl_->diagnostics; }

const BodySpec& PhysicsWorld::body() const { return impl_->body; }

const PhysicsConfig& PhysicsWorld::config() const { return impl_->config; }

BulletContactTest PhysicsWorld::contactTest(const Eigen::Isometry3d& X_WB) {
  return impl_->contactTest(X_WB);
}

}  // namespace navbridge::sim
