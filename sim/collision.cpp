#include "sim/collision.h"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "sim/core/error.h"

namespace navbridge::sim {
namespace {

using Vec3 = Eigen::Vector3d;
using Model = fcl::BVHModel<fcl::OBBRSSd>;

// ---------------------------------------------------------------------------------------------
// Body query geometry.

struct BodyCylinder {
  double radius_m;
  double half_height_m;
  double centre_z_m;  // above the body origin
};

BodyCylinder queryCylinder(const BodySpec& body) {
  NAVBRIDGE_CHECK(body.radius_m > 0.0 && std::isfinite(body.radius_m),
                  "body radius must be finite and positive");
  const double bottom = bodyBottomHeight(body);
  NAVBRIDGE_CHECK(body.height_m > bottom && std::isfinite(body.height_m),
                  "body height must exceed its step height");
  return {body.radius_m, 0.5 * (body.height_m - bottom), 0.5 * (body.height_m + bottom)};
}

Vec3 cylinderCentre(const BodyCylinder& c, const Eigen::Isometry3d& X_WB) {
  return X_WB.translation() + Vec3(0.0, 0.0, c.centre_z_m);
}

void checkFinite(const Eigen::Isometry3d& X_WB, const char* what) {
  NAVBRIDGE_CHECK(X_WB.translation().allFinite(), std::string(what) + " has a non-finite position");
}

// ---------------------------------------------------------------------------------------------
// A depth-first traversal stack that lives on the call stack for any sane hierarchy depth and
// only spills to the heap for degenerate ones.

class NodeStack {
 public:
  void push(int node) {
    if (size_ < kInline) {
      inline_[size_] = node;
    } else {
      overflow_.push_back(node);
    }
    ++size_;
  }
  bool empty() const { return size_ == 0; }
  int pop() {
    --size_;
    if (size_ < kInline) return inline_[size_];
    const int node = overflow_.back();
    overflow_.pop_back();
    return node;
  }

 private:
  static constexpr std::size_t kInline = 256;
  std::array<int, kInline> inline_{};
  std::vector<int> overflow_;
  std::size_t size_ = 0;
};

// ---------------------------------------------------------------------------------------------
// Segment against oriented boxes and triangles.

// True when the segment o + t * d, t in [0, t_max], meets the box (inflated by `slack`).
bool segmentHitsObb(const fcl::OBBd& box, const Vec3& o, const Vec3& d, double t_max,
                    double slack) {
  const Vec3 o_B = box.axis.transpose() * (o - box.To);
  const Vec3 d_B = box.axis.transpose() * d;
  double t0 = 0.0;
  double t1 = t_max;
  for (int i = 0; i < 3; ++i) {
    const double e = box.extent[i] + slack;
    if (std::abs(d_B[i]) < 1e-300) {
      if (std::abs(o_B[i]) > e) return false;
      continue;
    }
    double ta = (-e - o_B[i]) / d_B[i];
    double tb = (e - o_B[i]) / d_B[i];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

// Two-sided Moeller-Trumbore: the parameter t in [0, t_max] where o + t * d crosses the
// triangle, or a negative value.
double segmentTriangle(const Vec3& o, const Vec3& d, const Vec3& a, const Vec3& b, const Vec3& c,
                       double t_max) {
  const Vec3 e1 = b - a;
  const Vec3 e2 = c - a;
  const Vec3 p = d.cross(e2);
  const double det = e1.dot(p);
  const double scale = e1.norm() * e2.norm() * d.norm();
  if (!(std::abs(det) > 1e-14 * scale)) return -1.0;  // parallel or degenerate
  const double inv = 1.0 / det;
  const Vec3 s = o - a;
  const double u = s.dot(p) * inv;
  if (u < 0.0 || u > 1.0) return -1.0;
  const Vec3 q = s.cross(e1);
  const double v = d.dot(q) * inv;
  if (v < 0.0 || u + v > 1.0) return -1.0;
  const double t = e2.dot(q) * inv;
  if (t < 0.0 || t > t_max) return -1.0;
  return t;
}

// ---------------------------------------------------------------------------------------------
// GJK distance between two convex sets given by support mappings. Used by sweep(): FCL has no
// shape for a swept cylinder, and its continuous collision for meshes is approximate.

struct SupportPoint {
  Vec3 w;  // a - b, a point of the Minkowski difference
  Vec3 a;
  Vec3 b;
};

struct GjkOutput {
  double distance = 0.0;
  bool intersecting = false;
  Vec3 p_a = Vec3::Zero();
  Vec3 p_b = Vec3::Zero();
};

// Closest point to the origin on segment (p, q): barycentric weight of q in [0, 1].
double closestOnSegment(const Vec3& p, const Vec3& q) {
  const Vec3 pq = q - p;
  const double len2 = pq.squaredNorm();
  if (len2 <= 0.0) return 0.0;
  return std::clamp(-p.dot(pq) / len2, 0.0, 1.0);
}

// Closest point to the origin on triangle (a, b, c) (Ericson, Real-Time Collision Detection,
// 5.1.5), as barycentric weights.
std::array<double, 3> closestOnTriangle(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a;
  const Vec3 ac = c - a;
  const Vec3 ap = -a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return {1.0, 0.0, 0.0};
  const Vec3 bp = -b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return {0.0, 1.0, 0.0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double v = d1 / (d1 - d3);
    return {1.0 - v, v, 0.0};
  }
  const Vec3 cp = -c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return {0.0, 0.0, 1.0};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double w = d2 / (d2 - d6);
    return {1.0 - w, 0.0, w};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0.0, 1.0 - w, w};
  }
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0.0)) return {1.0, 0.0, 0.0};  // degenerate triangle
  const double v = vb / denom;
  const double w = vc / denom;
  return {1.0 - v - w, v, w};
}

// Reduces `s` (n points) to the sub-simplex whose hull holds the point closest to the origin and
// returns that point. Sets `inside` when the origin lies in a full tetrahedron.
Vec3 reduceSimplex(std::array<SupportPoint, 4>& s, int& n, std::array<double, 4>& lambda,
                   bool& inside) {
  inside = false;
  if (n == 1) {
    lambda[0] = 1.0;
    return s[0].w;
  }
  if (n == 2) {
    const double t = closestOnSegment(s[0].w, s[1].w);
    if (t <= 0.0) {
      n = 1;
      lambda[0] = 1.0;
      return s[0].w;
    }
    if (t >= 1.0) {
      s[0] = s[1];
      n = 1;
      lambda[0] = 1.0;
      return s[0].w;
    }
    lambda[0] = 1.0 - t;
    lambda[1] = t;
    return lambda[0] * s[0].w + lambda[1] * s[1].w;
  }
  if (n == 3) {
    const auto bary = closestOnTriangle(s[0].w, s[1].w, s[2].w);
    std::array<SupportPoint, 4> kept;
    int m = 0;
    Vec3 v = Vec3::Zero();
    for (int i = 0; i < 3; ++i) {
      if (bary[i] > 0.0) {
        kept[m] = s[i];
        lambda[m] = bary[i];
        v += bary[i] * s[i].w;
        ++m;
      }
    }
    s = kept;
    n = m;
    return v;
  }
  // Tetrahedron: the origin is inside unless it lies outside some face; then the answer is the
  // closest point over the faces it lies outside of.
  static constexpr int kFaces[4][4] = {{0, 1, 2, 3}, {0, 1, 3, 2}, {0, 2, 3, 1}, {1, 2, 3, 0}};
  double best = std::numeric_limits<double>::infinity();
  int best_face = -1;
  std::array<double, 3> best_bary{};
  const double volume = (s[1].w - s[0].w).cross(s[2].w - s[0].w).dot(s[3].w - s[0].w);
  const bool flat = std::abs(volume) < 1e-30;
  for (int f = 0; f < 4; ++f) {
    const Vec3& a = s[kFaces[f][0]].w;
    const Vec3& b = s[kFaces[f][1]].w;
    const Vec3& c = s[kFaces[f][2]].w;
    const Vec3& opposite = s[kFaces[f][3]].w;
    const Vec3 normal = (b - a).cross(c - a);
    const double side_origin = normal.dot(-a);
    const double side_opposite = normal.dot(opposite - a);
    const bool outside = flat || side_origin * side_opposite < 0.0;
    if (!outside) continue;
    const auto bary = closestOnTriangle(a, b, c);
    const Vec3 v = bary[0] * a + bary[1] * b + bary[2] * c;
    const double d2 = v.squaredNorm();
    if (d2 < best) {
      best = d2;
      best_face = f;
      best_bary = bary;
    }
  }
  if (best_face < 0) {
    inside = true;
    return Vec3::Zero();
  }
  std::array<SupportPoint, 4> kept;
  int m = 0;
  Vec3 v = Vec3::Zero();
  for (int i = 0; i < 3; ++i) {
    if (best_bary[i] > 0.0) {
      kept[m] = s[kFaces[best_face][i]];
      lambda[m] = best_bary[i];
      v += best_bary[i] * kept[m].w;
      ++m;
    }
  }
  s = kept;
  n = m;
  return v;
}

template <class ShapeA, class ShapeB>
GjkOutput gjkDistance(const ShapeA& shape_a, const ShapeB& shape_b, Vec3 v) {
  if (!(v.squaredNorm() > 1e-24)) v = Vec3::UnitX();
  std::array<SupportPoint, 4> s;
  std::array<double, 4> lambda{};
  int n = 0;
  GjkOutput out;
  bool inside = false;
  for (int iter = 0; iter < 96; ++iter) {
    SupportPoint p;
    p.a = shape_a.support(-v);
    p.b = shape_b.support(v);
    p.w = p.a - p.b;
    const double vv = v.squaredNorm();
    // Converged: the new point does not get closer to the origin than v (van den Bergen).
    if (n > 0 && vv - v.dot(p.w) <= 1e-12 * vv + 1e-24) break;
    bool duplicate = false;
    for (int i = 0; i < n; ++i) duplicate = duplicate || (s[i].w - p.w).squaredNorm() < 1e-26;
    if (duplicate) break;
    s[n++] = p;
    v = reduceSimplex(s, n, lambda, inside);
    if (inside || v.squaredNorm() < 1e-24) {
      out.intersecting = true;
      break;
    }
  }
  out.p_a.setZero();
  out.p_b.setZero();
  for (int i = 0; i < n; ++i) {
    out.p_a += lambda[i] * s[i].a;
    out.p_b += lambda[i] * s[i].b;
  }
  out.distance = out.intersecting ? 0.0 : v.norm();
  return out;
}

struct TriangleSupport {
  Vec3 v[3];
  Vec3 support(const Vec3& dir) const {
    const double d0 = dir.dot(v[0]);
    const double d1 = dir.dot(v[1]);
    const double d2 = dir.dot(v[2]);
    if (d0 >= d1 && d0 >= d2) return v[0];
    return d1 >= d2 ? v[1] : v[2];
  }
};

// A vertical cylinder (centre, radius, half height) swept along `motion` (zero: not swept).
struct SweptCylinderSupport {
  Vec3 centre;
  double radius;
  double half_height;
  Vec3 motion;
  Vec3 support(const Vec3& dir) const {
    Vec3 p = centre;
    const double h = std::hypot(dir.x(), dir.y());
    if (h > 1e-300) {
      p.x() += radius * dir.x() / h;
      p.y() += radius * dir.y() / h;
    }
    p.z() += dir.z() >= 0.0 ? half_height : -half_height;
    if (dir.dot(motion) > 0.0) p += motion;
    return p;
  }
};

// The box bounding a vertical cylinder swept from `centre` along `motion`, inflated by `slack`.
fcl::OBBd sweptBox(const Vec3& centre, const BodyCylinder& c, const Vec3& motion, double slack) {
  const double horizontal = std::hypot(motion.x(), motion.y());
  Vec3 u = horizontal > 1e-12 ? Vec3(motion.x() / horizontal, motion.y() / horizontal, 0.0)
                              : Vec3::UnitX();
  const Vec3 w = Vec3::UnitZ();
  const Vec3 v = w.cross(u);
  fcl::OBBd box;
  box.axis.col(0) = u;
  box.axis.col(1) = v;
  box.axis.col(2) = w;
  box.To = centre + 0.5 * motion;
  box.extent = Vec3(0.5 * horizontal + c.radius_m + slack, c.radius_m + slack,
                    c.half_height_m + 0.5 * std::abs(motion.z()) + slack);
  return box;
}

}  // namespace

double bodyBottomHeight(const BodySpec& body) {
  return std::max(body.max_step_height_m, kMinBodyBottomM);
}

std::array<Eigen::Vector2d, kGroundProbeCount> groundProbeOffsets(const BodySpec& body) {
  std::array<Eigen::Vector2d, kGroundProbeCount> out;
  out[0] = Eigen::Vector2d::Zero();
  const double ring = kGroundProbeRingFraction * body.radius_m;
  const double diagonal = ring * std::sqrt(0.5);
  out[1] = {ring, 0.0};
  out[2] = {diagonal, diagonal};
  out[3] = {0.0, ring};
  out[4] = {-diagonal, diagonal};
  out[5] = {-ring, 0.0};
  out[6] = {-diagonal, -diagonal};
  out[7] = {0.0, -ring};
  out[8] = {diagonal, -diagonal};
  return out;
}

struct CollisionWorld::Impl {
  std::shared_ptr<Model> model;  // null for an empty scene
  std::vector<int> triangle_object;

  Vec3 vertex(int triangle, int corner) const {
    return model->vertices[model->tri_indices[triangle][corner]];
  }

  // Closest hit of the segment o + t * d, t in [0, 1]; with `any`, the first hit found.
  RayHit cast(const Vec3& o, const Vec3& d, bool any) const {
    RayHit hit;
    if (!model || !(d.squaredNorm() > 0.0)) return hit;
    double t_best = 1.0;
    int best = -1;
    NodeStack stack;
    stack.push(0);
    while (!stack.empty()) {
      const int id = stack.pop();
      const auto& node = model->getBV(id);
      if (!segmentHitsObb(node.bv.obb, o, d, t_best, 1e-7)) continue;
      if (node.isLeaf()) {
        const int tri = node.primitiveId();
        const double t =
            segmentTriangle(o, d, vertex(tri, 0), vertex(tri, 1), vertex(tri, 2), t_best);
        if (t >= 0.0 && (best < 0 || t < t_best)) {
          t_best = t;
          best = tri;
          if (any) break;
        }
        continue;
      }
      stack.push(node.rightChild());
      stack.push(node.leftChild());
    }
    if (best < 0) return hit;
    const Vec3 a = vertex(best, 0);
    Vec3 n = (vertex(best, 1) - a).cross(vertex(best, 2) - a).normalized();
    if (n.dot(d) > 0.0) n = -n;
    hit.hit = true;
    hit.fraction = t_best;
    hit.distance_m = t_best * d.norm();
    hit.p_W = o + t_best * d;
    hit.n_W = n;
    hit.triangle_index = best;
    hit.object_id = triangle_object[static_cast<std::size_t>(best)];
    return hit;
  }

  CollisionCheck check(const BodySpec& body, const Eigen::Isometry3d& X_WB,
                       bool want_contact) const {
    CollisionCheck out;
    checkFinite(X_WB, "X_WB");
    const BodyCylinder c = queryCylinder(body);
    if (!model) return out;
    const fcl::Cylinderd cylinder(c.radius_m, 2.0 * c.half_height_m);
    fcl::Transform3d tf = fcl::Transform3d::Identity();
    tf.translation() = cylinderCentre(c, X_WB);
    fcl::CollisionRequestd request(1, want_contact);
    // FCL's own GJK/EPA: for cylinder-triangle contacts its normals are right where libccd's
    // MPR gives tilted ones. Every query uses it, so isFree() and check() agree.
    request.gjk_solver_type = fcl::GST_INDEP;
    fcl::CollisionResultd result;
    fcl::collide(model.get(), fcl::Transform3d::Identity(), &cylinder, tf, request, result);
    if (!result.isCollision()) return out;
    const fcl::Contactd& contact = result.getContact(0);
    out.colliding = true;
    out.triangle_index = static_cast<int>(contact.b1);
    out.object_id = triangle_object[static_cast<std::size_t>(contact.b1)];
    if (want_contact) {
      out.p_W = contact.pos;
      // FCL's normal points from the cylinder (o2) into the mesh (o1) here; ours points from
      // the scene to the body.
      out.n_W = -contact.normal.normalized();
      // The depth along that normal: how far the triangle and the cylinder overlap when both
      // are projected on it (FCL's triangle contacts do not always fill it in).
      const int tri = out.triangle_index;
      double tri_max = -std::numeric_limits<double>::infinity();
      for (int k = 0; k < 3; ++k) tri_max = std::max(tri_max, out.n_W.dot(vertex(tri, k)));
      const SweptCylinderSupport body_shape{tf.translation(), c.radius_m, c.half_height_m,
                                            Vec3::Zero()};
      const double body_min = out.n_W.dot(body_shape.support(-out.n_W));
      out.penetration_m = std::max(0.0, tri_max - body_min);
    }
    return out;
  }
};

CollisionWorld::CollisionWorld(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  NAVBRIDGE_CHECK(scene.triangle_object.size() == scene.triangles.size(),
                  "scene needs one object id per triangle");
  impl_->triangle_object = scene.triangle_object;
  if (scene.triangles.empty()) return;
  std::vector<Vec3> vertices;
  vertices.reserve(scene.vertices.size());
  for (const Eigen::Vector3f& v : scene.vertices) vertices.push_back(v.cast<double>());
  std::vector<fcl::Triangle> triangles;
  triangles.reserve(scene.triangles.size());
  for (const Eigen::Vector3i& t : scene.triangles) {
    NAVBRIDGE_CHECK(t.minCoeff() >= 0 && t.maxCoeff() < static_cast<int>(vertices.size()),
                    "triangle vertex index out of range");
    triangles.emplace_back(static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]),
                           static_cast<std::size_t>(t[2]));
  }
  impl_->model = std::make_shared<Model>();
  impl_->model->beginModel(static_cast<int>(triangles.size()), static_cast<int>(vertices.size()));
  impl_->model->addSubModel(vertices, triangles);
  impl_->model->endModel();
  impl_->model->computeLocalAABB();
}

CollisionWorld::~CollisionWorld() = default;
CollisionWorld::CollisionWorld(CollisionWorld&&) noexcept = default;
CollisionWorld& CollisionWorld::operator=(CollisionWorld&&) noexcept = default;

bool CollisionWorld::isFree(const BodySpec& body, const Eigen::Isometry3d& X_WB) const {
  return !impl_->check(body, X_WB, false).colliding;
}

CollisionCheck CollisionWorld::check(const BodySpec& body, const Eigen::Isometry3d& X_WB) const {
  return impl_->check(body, X_WB, true);
}

ClearanceResult CollisionWorld::clearance(const BodySpec& body,
                                          const Eigen::Isometry3d& X_WB) const {
  ClearanceResult out;
  const CollisionCheck contact = impl_->check(body, X_WB, true);
  if (contact.colliding) {
    out.colliding = true;
    out.distance_m = 0.0;
    out.triangle_index = contact.triangle_index;
    out.object_id = contact.object_id;
    out.p_W_body = contact.p_W;
    out.p_W_scene = contact.p_W;
    return out;
  }
  if (!impl_->model) {
    out.distance_m = std::numeric_limits<double>::infinity();
    return out;
  }
  const BodyCylinder c = queryCylinder(body);
  const fcl::Cylinderd cylinder(c.radius_m, 2.0 * c.half_height_m);
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = cylinderCentre(c, X_WB);
  fcl::DistanceRequestd request(true);
  request.gjk_solver_type = fcl::GST_INDEP;  // as in check()
  fcl::DistanceResultd result;
  fcl::distance(impl_->model.get(), fcl::Transform3d::Identity(), &cylinder, tf, request, result);
  out.distance_m = std::max(0.0, result.min_distance);
  out.triangle_index = static_cast<int>(result.b1);
  if (result.b1 >= 0) out.object_id = impl_->triangle_object[static_cast<std::size_t>(result.b1)];
  out.p_W_scene = result.nearest_points[0];
  out.p_W_body = result.nearest_points[1];
  return out;
}

SweepResult CollisionWorld::sweep(const BodySpec& body, const Eigen::Isometry3d& X_WB0,
                                  const Eigen::Isometry3d& X_WB1) const {
  SweepResult out;
  checkFinite(X_WB0, "X_WB0");
  checkFinite(X_WB1, "X_WB1");
  const CollisionCheck start = impl_->check(body, X_WB0, true);
  if (start.colliding) {
    out.hit = true;
    out.start_in_collision = true;
    out.time_of_contact = 0.0;
    out.triangle_index = start.triangle_index;
    out.object_id = start.object_id;
    out.p_W = start.p_W;
    out.n_W = start.n_W;
    return out;
  }
  const Model* model = impl_->model.get();
  if (model == nullptr) return out;
  const BodyCylinder c = queryCylinder(body);
  const Vec3 centre0 = cylinderCentre(c, X_WB0);
  const Vec3 motion = X_WB1.translation() - X_WB0.translation();
  const double length = motion.norm();
  if (!(length > 0.0)) return out;

  double t_best = 1.0;
  int best = -1;
  Vec3 best_p_scene = Vec3::Zero();
  Vec3 best_normal = Vec3::Zero();
  fcl::OBBd box = sweptBox(centre0, c, motion, kSweepToleranceM);

  NodeStack stack;
  stack.push(0);
  while (!stack.empty()) {
    const int id = stack.pop();
    const auto& node = model->getBV(id);
    if (!node.bv.obb.overlap(box)) continue;
    if (!node.isLeaf()) {
      // Visit the child nearer the start first: early contacts shrink the search box.
      const int left = node.leftChild();
      const int right = node.rightChild();
      const double along_left = (model->getBV(left).bv.obb.To - centre0).dot(motion);
      const double along_right = (model->getBV(right).bv.obb.To - centre0).dot(motion);
      if (along_left <= along_right) {
        stack.push(right);
        stack.push(left);
      } else {
        stack.push(left);
        stack.push(right);
      }
      continue;
    }
    const int tri = node.primitiveId();
    const TriangleSupport triangle{
        {impl_->vertex(tri, 0), impl_->vertex(tri, 1), impl_->vertex(tri, 2)}};
    const Vec3 tri_centre = (triangle.v[0] + triangle.v[1] + triangle.v[2]) / 3.0;
    // Does the triangle meet the volume swept over [0, t_best] at all?
    const SweptCylinderSupport swept{centre0, c.radius_m, c.half_height_m, t_best * motion};
    const GjkOutput whole = gjkDistance(swept, triangle, centre0 - tri_centre);
    if (!whole.intersecting && whole.distance > kSweepToleranceM) continue;
    // Conservative advancement on this convex pair: the distance along a straight translation
    // is a convex function of t, so stepping by distance / closing speed never passes the
    // first contact, and a non-positive closing speed means it never comes.
    double t = 0.0;
    bool hit = false;
    GjkOutput g;
    for (int iter = 0; iter < 64; ++iter) {
      const SweptCylinderSupport at{centre0 + t * motion, c.radius_m, c.half_height_m,
                                    Vec3::Zero()};
      g = gjkDistance(at, triangle, at.centre - tri_centre);
      if (g.intersecting || g.distance <= kSweepToleranceM) {
        hit = true;
        break;
      }
      const Vec3 n = (g.p_b - g.p_a) / g.distance;  // from the body toward the triangle
      const double closing = motion.dot(n);
      if (!(closing > 0.0)) break;
      t += g.distance / closing;
      if (t >= t_best) break;
    }
    if (!hit || t >= t_best || (best >= 0 && t == t_best)) continue;
    t_best = t;
    best = tri;
    best_p_scene = g.p_b;
    // At contact the closest points are within the tolerance of each other and their
    // difference has no reliable direction; take it 1 mm of travel earlier.
    const double t_back = std::max(0.0, t - 1e-3 / length);
    const SweptCylinderSupport before{centre0 + t_back * motion, c.radius_m, c.half_height_m,
                                      Vec3::Zero()};
    const GjkOutput g_back = gjkDistance(before, triangle, before.centre - tri_centre);
    const Vec3 away = g_back.p_a - g_back.p_b;
    best_normal = away.norm() > 1e-9 ? Vec3(away.normalized()) : Vec3(-motion / length);
    box = sweptBox(centre0, c, t_best * motion, kSweepToleranceM);
  }
  if (best < 0) return out;
  out.hit = true;
  out.time_of_contact = t_best;
  out.triangle_index = best;
  out.object_id = impl_->triangle_object[static_cast<std::size_t>(best)];
  out.p_W = best_p_scene;
  out.n_W = best_normal;
  return out;
}

RayHit CollisionWorld::castRay(const Eigen::Vector3d& p_W_from,
                               const Eigen::Vector3d& p_W_to) const {
  NAVBRIDGE_CHECK(p_W_from.allFinite() && p_W_to.allFinite(), "ray end points must be finite");
  return impl_->cast(p_W_from, p_W_to - p_W_from, false);
}

RayHit CollisionWorld::groundBelow(double x_m, double y_m, double z_from_m,
                                   double max_drop_m) const {
  NAVBRIDGE_CHECK(max_drop_m >= 0.0, "max_drop_m must be >= 0");
  return castRay({x_m, y_m, z_from_m}, {x_m, y_m, z_from_m - max_drop_m});
}

SupportResult CollisionWorld::supportBelow(const BodySpec& body, double x_m, double y_m,
                                           double z_from_m, double max_drop_m) const {
  SupportResult out;
  const double min_normal_z = std::cos(body.max_slope_rad);
  for (const Eigen::Vector2d& offset : groundProbeOffsets(body)) {
    const RayHit hit = groundBelow(x_m + offset.x(), y_m + offset.y(), z_from_m, max_drop_m);
    if (!hit.hit) continue;
    if (hit.n_W.z() < min_normal_z) {
      ++out.steep_probes;
      continue;
    }
    ++out.walkable_probes;
    if (!out.found || hit.p_W.z() > out.z_m) {
      out.found = true;
      out.z_m = hit.p_W.z();
      out.n_W = hit.n_W;
      out.triangle_index = hit.triangle_index;
      out.object_id = hit.object_id;
    }
  }
  return out;
}

bool CollisionWorld::lineOfSight(const Eigen::Vector3d& p_W_a, const Eigen::Vector3d& p_W_b) const {
  NAVBRIDGE_CHECK(p_W_a.allFinite() && p_W_b.allFinite(), "line end points must be finite");
  // Shrink the segment by a hair so that end points lying on a surface do not block.
  const Vec3 d = p_W_b - p_W_a;
  const double len = d.norm();
  if (!(len > 2e-9)) return true;
  const double eps = 1e-9 / len;
  const Vec3 from = p_W_a + eps * d;
  return !impl_->cast(from, (1.0 - 2.0 * eps) * d, true).hit;
}

std::size_t CollisionWorld::triangleCount() const { return impl_->triangle_object.size(); }

int CollisionWorld::objectIdOfTriangle(int index) const {
  NAVBRIDGE_CHECK(index >= 0 && index < static_cast<int>(impl_->triangle_object.size()),
                  "triangle index out of range");
  return impl_->triangle_object[static_cast<std::size_t>(index)];
}

std::size_t CollisionWorld::memoryBytes() const {
  std::size_t bytes = impl_->triangle_object.capacity() * sizeof(int);
  if (const Model* m = impl_->model.get()) {
    bytes += static_cast<std::size_t>(m->getNumBVs()) * sizeof(fcl::BVNode<fcl::OBBRSSd>);
    bytes += static_cast<std::size_t>(m->num_vertices) * sizeof(Vec3);
    bytes += static_cast<std::size_t>(m->num_tris) * (sizeof(fcl::Triangle) + sizeof(unsigned));
  }
  return bytes;
}

}  // namespace navbridge::sim
