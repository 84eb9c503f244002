#include "engine/mesh/embree_scene.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace binpick {
namespace {

// Embree reports errors through a callback; keep the last message of this thread.
thread_local std::string g_embree_error;

void EmbreeErrorFunction(void* /*user*/, RTCError code, const char* message) {
  g_embree_error = absl::StrCat("Embree error ", static_cast<int>(code), ": ", message ? message : "");
}

// Embree's device configuration: its instruction set is picked at run time from the CPU (SSE4.2, AVX2 or
// AVX-512), and the traversal order, so near-equal hits, can differ between them. BINPICK_EMBREE_ISA (sse4.2,
// avx2, avx512) forces one, so the suite can be run as on a CPU without AVX-512; unset, Embree chooses.
std::string DeviceConfig() {
  const char* isa = std::getenv("BINPICK_EMBREE_ISA");
  return isa != nullptr && *isa != '\0' ? absl::StrCat("isa=", isa) : std::string();
}

// One device per process: creating a device starts Embree's thread pool (milliseconds), scenes are cheap.
// Embree devices are thread-safe and reference counted; scenes keep it alive.
RTCDevice SharedDevice() {
  static RTCDevice device = [] {
    const std::string config = DeviceConfig();
    RTCDevice d = rtcNewDevice(config.empty() ? nullptr : config.c_str());
    if (d != nullptr) rtcSetDeviceErrorFunction(d, EmbreeErrorFunction, nullptr);
    return d;
  }();
  return device;
}

// Ray parameter where origin + t * direction meets the plane of triangle (a, b, c), in double with every sum
// written out in one order (no vectorised reduction whose order the compiler or Eigen may choose); NaN or infinity
// for a ray in the plane.
float RayPlaneDistance(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                       const Eigen::Vector3f& origin, const Eigen::Vector3f& direction) {
  const double ux = double{b.x()} - a.x(), uy = double{b.y()} - a.y(), uz = double{b.z()} - a.z();
  const double vx = double{c.x()} - a.x(), vy = double{c.y()} - a.y(), vz = double{c.z()} - a.z();
  const double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
  const double wx = double{a.x()} - origin.x(), wy = double{a.y()} - origin.y(), wz = double{a.z()} - origin.z();
  const double n_dot_w = nx * wx + ny * wy + nz * wz;
  const double n_dot_d = nx * direction.x() + ny * direction.y() + nz * direction.z();
  return static_cast<float>(n_dot_w / n_dot_d);
}

void FillRay(const Ray& ray, RTCRayHit* rh) {
  rh->ray.org_x = ray.origin_F.x();
  rh->ray.org_y = ray.origin_F.y();
  rh->ray.org_z = ray.origin_F.z();
  rh->ray.dir_x = ray.direction_F.x();
  rh->ray.dir_y = ray.direction_F.y();
  rh->ray.dir_z = ray.direction_F.z();
  rh->ray.tnear = ray.t_near;
  rh->ray.tfar = ray.t_far;
  rh->ray.time = 0.0f;
  rh->ray.mask = 0xFFFFFFFFu;
  rh->ray.id = 0;
  rh->ray.flags = 0;
  rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh->hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

}  // namespace

struct EmbreeScene::Impl {
  RTCScene scene = nullptr;
  // Indexed by Embree's geomID (= order of the input meshes).
  std::vector<int32_t> geometry_ids;
  std::vector<std::vector<Eigen::Vector3f>> face_normals_F;
  // The vertices (in F, as Embree has them) and triangles of each geometry, for HitDistance.
  std::vector<std::vector<Eigen::Vector3f>> vertices_F;
  std::vector<std::vector<std::array<int32_t, 3>>> triangles;
  int64_t num_triangles = 0;
  Eigen::AlignedBox3d bounds_F;

  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
  }

  // Adds `in` (its vertices placed in F, its face normals) as the next geometry. Internal when Embree fails.
  absl::Status AttachMesh(RTCDevice device, const EmbreeSceneMesh& in);

  // The ray parameter of the hit on triangle prim_id of geometry geom_id, computed in double from the triangle's
  // plane, so it does not depend on Embree's instruction set: its SSE4.2, AVX2 and AVX-512 kernels order (and
  // fuse) the float operations differently, so the same hit came back a few ulps apart (up to ~6 um at 0.5 m),
  // and every depth rendered, hence every search on it, differed between CPUs. Embree still decides which
  // triangle is hit; t_embree is kept where the plane gives no answer (a ray in the triangle's plane).
  float HitDistance(unsigned geom_id, unsigned prim_id, const Ray& ray, float t_embree) const {
    const std::array<int32_t, 3>& tri = triangles[geom_id][prim_id];
    const std::vector<Eigen::Vector3f>& v = vertices_F[geom_id];
    const float t = RayPlaneDistance(v[tri[0]], v[tri[1]], v[tri[2]], ray.origin_F, ray.direction_F);
    return std::isfinite(t) ? t : t_embree;
  }

  RayHit ToHit(unsigned geom_id, unsigned prim_id, float t, const Ray& ray) const {
    RayHit hit;
    if (geom_id == RTC_INVALID_GEOMETRY_ID || geom_id >= geometry_ids.size()) return hit;
    hit.distance = HitDistance(geom_id, prim_id, ray, t);
    hit.geometry_id = geometry_ids[geom_id];
    hit.primitive_id = static_cast<int32_t>(prim_id);
    hit.normal_F = face_normals_F[geom_id][prim_id];
    return hit;
  }
};

EmbreeScene::EmbreeScene(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
EmbreeScene::EmbreeScene(EmbreeScene&&) noexcept = default;
EmbreeScene& EmbreeScene::operator=(EmbreeScene&&) noexcept = default;
EmbreeScene::~EmbreeScene() = default;

namespace {

// InvalidArgument for a null or empty mesh, a negative id, a non-finite pose or vertex, or a bad vertex index.
absl::Status ValidateSceneMeshes(const std::vector<EmbreeSceneMesh>& meshes) {
  if (meshes.empty()) return absl::InvalidArgumentError("EmbreeScene: no meshes given; pass at least one mesh");
  for (size_t m = 0; m < meshes.size(); ++m) {
    const EmbreeSceneMesh& in = meshes[m];
    if (in.mesh_M == nullptr || in.mesh_M->triangles.empty() || in.mesh_M->vertices.empty()) {
      return absl::InvalidArgumentError(absl::StrCat("EmbreeScene: mesh ", m, " is null or has no triangles"));
    }
    if (in.geometry_id < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("EmbreeScene: mesh ", m, " has negative geometry id ", in.geometry_id, "; use ids >= 0"));
    }
    if (!in.X_FM.matrix().allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat("EmbreeScene: mesh ", m, " has a non-finite pose X_FM"));
    }
    const auto num_vertices = static_cast<int64_t>(in.mesh_M->vertices.size());
    for (const auto& v : in.mesh_M->vertices) {
      if (!v.allFinite()) {
        return absl::InvalidArgumentError(absl::StrCat("EmbreeScene: mesh ", m, " has a non-finite vertex"));
      }
    }
    for (const auto& t : in.mesh_M->triangles) {
      for (int32_t i : t) {
        if (i < 0 || i >= num_vertices) {
          return absl::InvalidArgumentError(
              absl::StrCat("EmbreeScene: mesh ", m, " has vertex index ", i, " out of [0, ", num_vertices, ")"));
        }
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status EmbreeScene::Impl::AttachMesh(RTCDevice device, const EmbreeSceneMesh& in) {
  const TriangleMesh& mesh = *in.mesh_M;
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  if (geom == nullptr) {
    return absl::InternalError(absl::StrCat("EmbreeScene: rtcNewGeometry failed: ", g_embree_error));
  }
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                               3 * sizeof(float), mesh.vertices.size()));
  auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                 3 * sizeof(unsigned), mesh.triangles.size()));
  if (vertices == nullptr || indices == nullptr) {
    rtcReleaseGeometry(geom);
    return absl::InternalError(absl::StrCat("EmbreeScene: buffer allocation failed: ", g_embree_error));
  }
  std::vector<Eigen::Vector3f> vertices_F(mesh.vertices.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d p_F = in.X_FM * mesh.vertices[i];
    bounds_F.extend(p_F);
    vertices_F[i] = p_F.cast<float>();
    vertices[3 * i + 0] = vertices_F[i].x();
    vertices[3 * i + 1] = vertices_F[i].y();
    vertices[3 * i + 2] = vertices_F[i].z();
  }
  std::vector<Eigen::Vector3f> normals_F(mesh.triangles.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) indices[3 * t + k] = static_cast<unsigned>(tri[k]);
    // In double, from the original vertices: small triangles keep an accurate normal.
    const Eigen::Vector3d a = in.X_FM * mesh.vertices[tri[0]];
    const Eigen::Vector3d n = (in.X_FM * mesh.vertices[tri[1]] - a).cross(in.X_FM * mesh.vertices[tri[2]] - a);
    const double length = n.norm();
    normals_F[t] = length > 0.0 ? Eigen::Vector3f((n / length).cast<float>()) : Eigen::Vector3f::Zero().eval();
  }
  rtcCommitGeometry(geom);
  rtcAttachGeometryByID(scene, geom, static_cast<unsigned>(geometry_ids.size()));
  rtcReleaseGeometry(geom);
  geometry_ids.push_back(in.geometry_id);
  face_normals_F.push_back(std::move(normals_F));
  this->vertices_F.push_back(std::move(vertices_F));
  triangles.push_back(mesh.triangles);
  num_triangles += static_cast<int64_t>(mesh.triangles.size());
  return absl::OkStatus();
}

absl::StatusOr<EmbreeScene> EmbreeScene::Build(const std::vector<EmbreeSceneMesh>& meshes) {
  if (absl::Status s = ValidateSceneMeshes(meshes); !s.ok()) return s;
  RTCDevice device = SharedDevice();
  if (device == nullptr) {
    return absl::InternalError(absl::StrCat("EmbreeScene: rtcNewDevice(\"", DeviceConfig(), "\") failed with error ",
                                            static_cast<int>(rtcGetDeviceError(nullptr)),
                                            " (BINPICK_EMBREE_ISA must be unset or one of sse4.2, avx2, avx512 "
                                            "that this CPU has)"));
  }
  auto impl = std::make_unique<Impl>();
  impl->scene = rtcNewScene(device);
  if (impl->scene == nullptr) {
    return absl::InternalError(absl::StrCat("EmbreeScene: rtcNewScene failed: ", g_embree_error));
  }
  // Robust traversal: no missed hits on shared edges (needed by the parity test).
  rtcSetSceneFlags(impl->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl->scene, RTC_BUILD_QUALITY_HIGH);
  for (const EmbreeSceneMesh& in : meshes) {
    if (absl::Status s = impl->AttachMesh(device, in); !s.ok()) return s;
  }
  rtcCommitScene(impl->scene);
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE) {
    return absl::InternalError(absl::StrCat("EmbreeScene: scene build failed: ", g_embree_error));
  }
  return EmbreeScene(std::move(impl));
}

RayHit EmbreeScene::CastRay(const Ray& ray) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  FillRay(ray, &rh);
  rtcIntersect1(impl_->scene, &context, &rh);
  return impl_->ToHit(rh.hit.geomID, rh.hit.primID, rh.ray.tfar, ray);
}

void EmbreeScene::CastRays(const std::vector<Ray>& rays, std::vector<RayHit>* hits) const {
  hits->assign(rays.size(), RayHit{});
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // callers batch neighbouring pixels / points
  alignas(64) RTCRayHit16 packet;
  alignas(64) int valid[16];
  for (size_t begin = 0; begin < rays.size(); begin += 16) {
    const size_t count = std::min<size_t>(16, rays.size() - begin);
    for (size_t k = 0; k < 16; ++k) {
      const bool active = k < count;
      valid[k] = active ? -1 : 0;
      const Ray& ray = rays[begin + (active ? k : 0)];
      packet.ray.org_x[k] = ray.origin_F.x();
      packet.ray.org_y[k] = ray.origin_F.y();
      packet.ray.org_z[k] = ray.origin_F.z();
      packet.ray.dir_x[k] = ray.direction_F.x();
      packet.ray.dir_y[k] = ray.direction_F.y();
      packet.ray.dir_z[k] = ray.direction_F.z();
      packet.ray.tnear[k] = ray.t_near;
      packet.ray.tfar[k] = ray.t_far;
      packet.ray.time[k] = 0.0f;
      packet.ray.mask[k] = 0xFFFFFFFFu;
      packet.ray.id[k] = static_cast<unsigned>(k);
      packet.ray.flags[k] = 0;
      packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      packet.hit.primID[k] = RTC_INVALID_GEOMETRY_ID;
      packet.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, impl_->scene, &context, &packet);
    for (size_t k = 0; k < count; ++k) {
      (*hits)[begin + k] =
          impl_->ToHit(packet.hit.geomID[k], packet.hit.primID[k], packet.ray.tfar[k], rays[begin + k]);
    }
  }
}

bool EmbreeScene::Occluded(const Ray& ray) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  FillRay(ray, &rh);
  rtcOccluded1(impl_->scene, &context, &rh.ray);
  return rh.ray.tfar < 0.0f;  // Embree sets tfar = -inf when something is hit
}

int EmbreeScene::CountCrossings(const Ray& ray, int32_t geometry_id) const {
  // Walks the hits front to back, restarting just past each one. The step is relative to the distance so it
  // stays above float resolution far from the origin, and far below any feature size (1e-6 of the distance).
  int crossings = 0;
  Ray walk = ray;
  for (int guard = 0; guard < 100000; ++guard) {
    const RayHit hit = CastRay(walk);
    if (!hit.hit()) break;
    if (hit.geometry_id == geometry_id) ++crossings;
    const float step = std::max(1e-7f, 1e-6f * std::abs(hit.distance));
    // Past the hit and past the last start: the exact distance may lie a few ulps before Embree's.
    walk.t_near = std::max(hit.distance, walk.t_near) + step;
    if (!(walk.t_near < walk.t_far)) break;
  }
  return crossings;
}

bool EmbreeScene::IsInside(const Eigen::Vector3f& p_F, int32_t geometry_id) const {
  // Skew directions, none along an axis or a box diagonal, so axis-aligned meshes are not hit on edges.
  static const Eigen::Vector3f kDirections[3] = {Eigen::Vector3f(0.5377f, 0.8184f, 0.2025f).normalized(),
                                                 Eigen::Vector3f(-0.7219f, 0.1322f, 0.6793f).normalized(),
                                                 Eigen::Vector3f(0.1903f, -0.5561f, -0.8090f).normalized()};
  int inside_votes = 0;
  for (const Eigen::Vector3f& d : kDirections) {
    Ray ray;
    ray.origin_F = p_F;
    ray.direction_F = d;
    if (CountCrossings(ray, geometry_id) % 2 == 1) ++inside_votes;
  }
  return inside_votes >= 2;
}

int EmbreeScene::num_meshes() const { return static_cast<int>(impl_->geometry_ids.size()); }
int64_t EmbreeScene::num_triangles() const { return impl_->num_triangles; }
const Eigen::AlignedBox3d& EmbreeScene::bounds_F() const { return impl_->bounds_F; }

}  // namespace binpick
