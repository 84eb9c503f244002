#include "engine/recognition3d/pose_verification.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/recognition3d/point_grid.h"

namespace binpick {

absl::StatusOr<SceneRangeImage> SceneRangeImage::Build(const PointCloud& cloud_S, int max_side_px) {
  std::vector<Eigen::Vector3f> points;
  points.reserve(cloud_S.size());
  Eigen::Vector3f mean_dir = Eigen::Vector3f::Zero();
  for (const auto& p : cloud_S.points) {
    if (!p.allFinite() || p.norm() < 1e-6f) continue;
    points.push_back(p);
    mean_dir += p.normalized();
  }
  if (points.empty() || mean_dir.norm() < 1e-6f) {
    return absl::InvalidArgumentError("range image: the cloud has no finite point in front of the sensor");
  }
  mean_dir.normalize();
  SceneRangeImage img;
  // R_VS: rows are V's axes expressed in S; V's +z = mean viewing direction.
  const Eigen::Vector3f z = mean_dir;
  const Eigen::Vector3f a = std::abs(z.x()) < 0.9f ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitY();
  const Eigen::Vector3f x = (a - a.dot(z) * z).normalized();
  const Eigen::Vector3f y = z.cross(x);
  img.R_VS_.row(0) = x;
  img.R_VS_.row(1) = y;
  img.R_VS_.row(2) = z;

  // Angular point spacing: median nearest-neighbour distance over depth of up to 400 strided points.
  Eigen::AlignedBox3f box;
  for (const auto& p : points) box.extend(p);
  const float guess = std::max(box.diagonal().norm() / 100.0f, 1e-5f);
  const PointGrid grid(&points, guess);
  std::vector<float> ratios;
  std::vector<int32_t> near;
  const size_t stride = std::max<size_t>(1, points.size() / 400);
  for (size_t i = 0; i < points.size(); i += stride) {
    near.clear();
    grid.RadiusSearch(points[i], guess, &near);
    float best = std::numeric_limits<float>::infinity();
    for (const int32_t j : near) {
      const float d = (points[j] - points[i]).norm();
      if (static_cast<size_t>(j) != i && d > 0.0f) best = std::min(best, d);
    }
    if (std::isfinite(best)) ratios.push_back(best / (img.R_VS_ * points[i]).z());
  }
  double angle = 1e-3;
  if (!ratios.empty()) {
    std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
    angle = std::max(1e-5, static_cast<double>(ratios[ratios.size() / 2]));
  }
  // Image extent in normalised coordinates.
  float u_min = std::numeric_limits<float>::max(), u_max = -u_min, v_min = u_min, v_max = -u_min;
  for (const auto& p : points) {
    const Eigen::Vector3f q = img.R_VS_ * p;
    if (q.z() <= 0.0f) continue;
    u_min = std::min(u_min, q.x() / q.z()), u_max = std::max(u_max, q.x() / q.z());
    v_min = std::min(v_min, q.y() / q.z()), v_max = std::max(v_max, q.y() / q.z());
  }
  if (u_min > u_max) return absl::InvalidArgumentError("range image: no point in front of the sensor");
  const double side = std::max(u_max - u_min, v_max - v_min);
  angle = std::max(angle, side / max_side_px);
  img.pixel_angle_ = angle;
  img.f_ = static_cast<float>(1.0 / angle);
  img.width_ = static_cast<int>((u_max - u_min) * img.f_) + 3;
  img.height_ = static_cast<int>((v_max - v_min) * img.f_) + 3;
  img.cx_ = -u_min * img.f_ + 1.0f;
  img.cy_ = -v_min * img.f_ + 1.0f;
  img.depth_.assign(static_cast<size_t>(img.width_) * img.height_, std::numeric_limits<float>::infinity());
  for (const auto& p : points) {
    float d;
    const int32_t px = img.PixelOf(p, &d);
    if (px >= 0) img.depth_[px] = std::min(img.depth_[px], d);
  }
  return img;
}

int32_t SceneRangeImage::PixelOf(const Eigen::Vector3f& p_S, float* depth_m) const {
  const Eigen::Vector3f q = R_VS_ * p_S;
  if (q.z() <= 1e-6f) return -1;
  const int u = static_cast<int>(std::floor(f_ * q.x() / q.z() + cx_));
  const int v = static_cast<int>(std::floor(f_ * q.y() / q.z() + cy_));
  *depth_m = q.z();
  return Index(u, v);
}

double BinomialUpperTail(int k, int n, double p) {
  if (k <= 0) return 1.0;
  if (k > n) return 0.0;
  if (p <= 0.0) return 0.0;
  if (p >= 1.0) return 1.0;
  const double lp = std::log(p), lq = std::log1p(-p);
  const double lgn = std::lgamma(n + 1.0);
  double max_term = -std::numeric_limits<double>::infinity();
  std::vector<double> terms;
  terms.reserve(n - k + 1);
  for (int i = k; i <= n; ++i) {
    const double t = lgn - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0) + i * lp + (n - i) * lq;
    terms.push_back(t);
    max_term = std::max(max_term, t);
  }
  double sum = 0.0;
  for (const double t : terms) sum += std::exp(t - max_term);
  return std::min(1.0, std::exp(max_term + std::log(sum)));
}

namespace {

// Boundary evidence (see the header). The footprint is the predicted-visible points splatted 3x3 (the refine step
// is about a pixel); ring pixels lie within ring_px outside it. Each ring pixel with scene data is compared with
// the tangent plane of the first footprint point that reaches it; grazing planes (seen at more than 70 degrees)
// give no evidence and are skipped.
template <typename Footprint>
void MeasureBoundary(const std::vector<Footprint>& footprint, const SceneRangeImage& scene, float tol,
                     double point_spacing_m, int ring_px, VerificationResult* r) {
  if (footprint.empty() || ring_px < 1) return;
  const int w = scene.width();
  // Splat radius per point: the model points are point_spacing_m apart, which may span several pixels.
  const auto splat_of = [&](const Footprint& f) {
    return std::clamp(static_cast<int>(std::ceil(0.75 * point_spacing_m / (scene.pixel_angle_rad() * f.p_S.norm()))),
                      1, 8);
  };
  int u0 = w, v0 = scene.height(), u1 = -1, v1 = -1, max_splat = 1;
  for (const auto& f : footprint) {
    u0 = std::min(u0, f.px % w), u1 = std::max(u1, f.px % w);
    v0 = std::min(v0, f.px / w), v1 = std::max(v1, f.px / w);
    max_splat = std::max(max_splat, splat_of(f));
  }
  const int reach = max_splat + ring_px;
  u0 -= reach, v0 -= reach, u1 += reach, v1 += reach;
  const int bw = u1 - u0 + 1, bh = v1 - v0 + 1;
  std::vector<uint8_t> state(static_cast<size_t>(bw) * bh, 0);  // 1 footprint, 2 ring pixel already counted
  for (const auto& f : footprint) {
    const int u = f.px % w - u0, v = f.px / w - v0, sp = splat_of(f);
    for (int dv = -sp; dv <= sp; ++dv) {
      for (int du = -sp; du <= sp; ++du) state[static_cast<size_t>(v + dv) * bw + (u + du)] = 1;
    }
  }
  for (const auto& f : footprint) {
    const int fu = f.px % w, fv = f.px / w;
    const int margin = splat_of(f) + ring_px;
    const float facing = f.n_S.dot(-f.p_S.normalized());
    const bool grazing = facing < 0.34f;  // cos 70 deg
    for (int dv = -margin; dv <= margin; ++dv) {
      for (int du = -margin; du <= margin; ++du) {
        uint8_t& s = state[static_cast<size_t>(fv + dv - v0) * bw + (fu + du - u0)];
        if (s != 0) continue;
        s = 2;
        if (grazing) continue;
        const int32_t q = scene.Index(fu + du, fv + dv);
        if (q < 0 || !std::isfinite(scene.depth(q))) continue;
        const Eigen::Vector3f ray = scene.RayOf(fu + du, fv + dv);
        const float denom = f.n_S.dot(ray);
        if (std::abs(denom) < 1e-6f) continue;
        const float plane_depth = f.n_S.dot(f.p_S) / denom;  // depth (in V) where the ray meets the tangent plane
        ++r->boundary_pixels;
        if (std::abs(scene.depth(q) - plane_depth) <= tol) ++r->boundary_continued;
      }
    }
  }
  r->boundary_continuation =
      r->boundary_pixels > 0 ? static_cast<double>(r->boundary_continued) / r->boundary_pixels : 0.0;
}

}  // namespace

PixelFit FitAtOwnPixels(const PartModel& model, const Eigen::Isometry3d& X_SO, const SceneRangeImage& scene,
                        float tolerance_m, int stride, double max_incidence_deg, std::vector<int>* explained_points,
                        std::vector<Eigen::Vector3f>* in_view_S) {
  const Eigen::Isometry3f X = X_SO.cast<float>();
  const Eigen::Vector3f toward_sensor_O = (X.inverse() * Eigen::Vector3f::Zero() - model.centre_O()).normalized();
  const int view = model.NearestView(toward_sensor_O);
  const float min_facing = static_cast<float>(std::cos(max_incidence_deg * M_PI / 180.0));
  const auto& points_O = model.refine_points_O();
  const auto& normals_O = model.refine_normals_O();
  PixelFit fit;
  for (size_t k = 0; k < points_O.size(); k += std::max(1, stride)) {
    if (!model.RefinePointVisible(view, static_cast<int>(k))) continue;
    const Eigen::Vector3f p_S = X * points_O[k];
    if ((X.linear() * normals_O[k]).dot(-p_S) <= min_facing * p_S.norm()) continue;
    float z_model;
    const int32_t px = scene.PixelOf(p_S, &z_model);
    if (px < 0) continue;
    if (in_view_S != nullptr) in_view_S->push_back(p_S);
    const float z = scene.depth(px);
    if (!std::isfinite(z)) continue;
    if (std::abs(z - z_model) <= tolerance_m) {
      ++fit.explained;
      if (explained_points != nullptr) explained_points->push_back(static_cast<int>(k));
    } else if (z > z_model) {
      ++fit.contradicted;
    }
  }
  return fit;
}

double QuickInlierFraction(const PartModel& model, const Eigen::Isometry3d& X_SO, const SceneRangeImage& scene,
                           float tolerance_m, int stride, double max_incidence_deg) {
  const PixelFit fit = FitAtOwnPixels(model, X_SO, scene, tolerance_m, stride, max_incidence_deg);
  return fit.explained + fit.contradicted > 0 ? static_cast<double>(fit.explained) / (fit.explained + fit.contradicted)
                                              : 0.0;
}

VerificationResult VerifyPose(const PartModel& model, const Eigen::Isometry3d& X_SO, const SceneRangeImage& scene,
                              const VerificationParams& params) {
  VerificationResult r;
  const Eigen::Isometry3f X = X_SO.cast<float>();
  const Eigen::Vector3f toward_sensor_O = (X.inverse() * Eigen::Vector3f::Zero() - model.centre_O()).normalized();
  const int view = model.NearestView(toward_sensor_O);
  const float tol = static_cast<float>(
      std::max(params.inlier_tolerance_rel * model.diameter_m(), params.min_inlier_tolerance_m));
  const auto& points_O = model.refine_points_O();
  const auto& normals_O = model.refine_normals_O();
  struct FootprintPoint {
    int32_t px;
    Eigen::Vector3f p_S, n_S;
  };
  std::vector<FootprintPoint> footprint;
  const float min_facing = static_cast<float>(std::cos(params.max_incidence_deg * M_PI / 180.0));
  for (size_t k = 0; k < points_O.size(); ++k) {
    if (!model.RefinePointVisible(view, static_cast<int>(k))) continue;
    const Eigen::Vector3f p_S = X * points_O[k];
    const Eigen::Vector3f n_S = X.linear() * normals_O[k];
    // Exact perspective facing test (the view table is orthographic), without grazing returns.
    if (n_S.dot(-p_S) <= min_facing * p_S.norm()) continue;
    ++r.predicted_visible;
    float z_model;
    const int32_t px = scene.PixelOf(p_S, &z_model);
    if (px < 0) {
      ++r.missing;
      continue;
    }
    footprint.push_back({px, p_S, n_S});
    const int u = px % scene.width(), v = px / scene.width();
    float best_diff = std::numeric_limits<float>::infinity();
    int32_t best_px = -1;
    bool any = false, any_in_front = false;
    for (int dv = -1; dv <= 1; ++dv) {
      for (int du = -1; du <= 1; ++du) {
        const int32_t q = scene.Index(u + du, v + dv);
        if (q < 0) continue;
        const float z = scene.depth(q);
        if (!std::isfinite(z)) continue;
        any = true;
        const float diff = std::abs(z - z_model);
        if (diff < best_diff) best_diff = diff, best_px = q;
        if (z < z_model - tol) any_in_front = true;
      }
    }
    if (!any) {
      ++r.missing;
    } else if (best_diff <= tol) {
      ++r.explained;
      r.explained_pixels.push_back(best_px);
    } else if (any_in_front) {
      ++r.occluded;
    } else {
      ++r.contradicted;
    }
  }
  const int n = r.explained + r.contradicted;
  r.inlier_fraction = n > 0 ? static_cast<double>(r.explained) / n : 0.0;
  r.visible_fraction = r.predicted_visible > 0 ? static_cast<double>(n) / r.predicted_visible : 0.0;
  r.p_value = BinomialUpperTail(r.explained, n, params.chance_inlier_rate);
  MeasureBoundary(footprint, scene, tol, model.params().refine_step_rel * model.diameter_m(), params.boundary_ring_px,
                  &r);
  r.accepted = n >= params.min_support && r.p_value < params.significance &&
               r.visible_fraction >= params.min_visible_fraction &&
               r.boundary_continuation <= params.max_boundary_continuation;
  return r;
}

}  // namespace binpick
