#pragma once
// The seed's statistical acceptance test of a pose hypothesis. At pose X_SO, the model's refine points that the
// sensor should see (front-facing and not self-occluded: the part model's precomputed views) are projected into a
// range image of the scene as seen from the sensor. Each such point is
//   explained    when the scene has a surface within the tolerance of it (3x3 pixel window),
//   contradicted when the scene only has surfaces behind it: the sensor saw THROUGH the model (free space violated),
//   occluded     when something in front hides it (neither for nor against), or missing without scene data.
// Under the null hypothesis "this is not the part", each of the n = explained + contradicted points is explained
// with the chance rate p0; the pose is accepted when P(X >= explained | Binomial(n, p0)) < significance
// and enough of its predicted-visible surface is in view (min_visible_fraction).
// Boundary evidence: a real part ends where its silhouette ends: just outside its footprint in the image the scene
// jumps (to what lies behind, or to what is in front). A pose "flush" with a larger surface (a flat face laid on the
// bin floor or a wall) has no such edge: the scene continues the part's tangent planes beyond its outline. Ring
// pixels just outside the footprint are compared with the tangent plane of the nearest model point; the pose is
// rejected when more than max_boundary_continuation of them continue it.
// Thread-safety: SceneRangeImage is immutable after Build; VerifyPose is a pure function.

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/status/statusor.h"
#include "engine/cloud/point_cloud.h"
#include "engine/recognition3d/part_model.h"

namespace binpick {

// The scene as a range image from the sensor origin (S origin): a virtual pinhole V at the S origin looking along
// the mean direction of the points, with one pixel per point spacing; each pixel keeps the nearest depth (z in V).
class SceneRangeImage {
 public:
  // From the finite points of cloud_S (metres; organized or not). InvalidArgument when no finite point lies in
  // front of the sensor.
  static absl::StatusOr<SceneRangeImage> Build(const PointCloud& cloud_S, int max_side_px = 2048);

  int width() const { return width_; }
  int height() const { return height_; }
  // Pixel index of p_S, or -1 when outside the image or behind the sensor; depth in V in *depth_m.
  int32_t PixelOf(const Eigen::Vector3f& p_S, float* depth_m) const;
  // Pixel index of (u, v), or -1 outside.
  int32_t Index(int u, int v) const { return (u < 0 || v < 0 || u >= width_ || v >= height_) ? -1 : v * width_ + u; }
  // Direction in S of the ray through the centre of pixel (u, v), scaled to depth 1 in V.
  Eigen::Vector3f RayOf(int u, int v) const {
    return R_VS_.transpose() * Eigen::Vector3f((u + 0.5f - cx_) / f_, (v + 0.5f - cy_) / f_, 1.0f);
  }
  // Nearest scene depth at a pixel (metres in V), +inf when the pixel has no point.
  float depth(int32_t pixel) const { return depth_[pixel]; }
  double pixel_angle_rad() const { return pixel_angle_; }

 private:
  Eigen::Matrix3f R_VS_ = Eigen::Matrix3f::Identity();
  float f_ = 1.0f, cx_ = 0.0f, cy_ = 0.0f;
  int width_ = 0, height_ = 0;
  double pixel_angle_ = 0.0;
  std::vector<float> depth_;
};

struct VerificationParams {
  double significance = 0.01;          // level of the binomial test
  // p0: the rate at which a wrong pose's visible points are explained by chance. Measured, not assumed: wrong
  // poses of flat parts half on a real one reach 0.88 (binpick-eval-3d prints the inlier fractions of correct and
  // false detections); 0.85 rejects those at p < 0.01 while 99 % of correct detections (inliers >= 0.86) pass.
  double chance_inlier_rate = 0.85;
  // Poses whose predicted-visible points are mostly "occluded" are untestable (a pose sunk into the floor or a wall
  // hides its contradictions): below this visible fraction the pose is rejected.
  double min_visible_fraction = 0.55;
  double inlier_tolerance_rel = 0.02;  // depth tolerance (of the diameter) for "explained"
  double min_inlier_tolerance_m = 0.0015;  // floor for the tolerance (sensor noise, metres)
  int min_support = 15;                // fewer explained + contradicted points: rejected (too little evidence)
  // Model points seen at more than this angle between their normal and the line of sight are not predicted: real
  // sensors lose such returns (and a tilted plate's thin sides are all of this kind).
  double max_incidence_deg = 75.0;
  int boundary_ring_px = 2;            // width of the ring outside the footprint that is checked for continuation
  double max_boundary_continuation = 0.5;  // above this share of continuing ring pixels: rejected (flush pose)
};

struct VerificationResult {
  int predicted_visible = 0;   // model points the sensor should see at this pose if nothing were in front
  int explained = 0;
  int contradicted = 0;        // scene seen through the model
  int occluded = 0;
  int missing = 0;
  double inlier_fraction = 0.0;   // explained / (explained + contradicted)
  double visible_fraction = 0.0;  // (explained + contradicted) / predicted_visible: share not occluded, with data
  double p_value = 1.0;
  int boundary_pixels = 0;        // ring pixels with scene data
  int boundary_continued = 0;     // of those, on the tangent plane of the part's nearest footprint point
  double boundary_continuation = 0.0;
  bool accepted = false;
  std::vector<int32_t> explained_pixels;  // range image pixels of the explained points (for overlap tests)
};

// Tests pose X_SO of `model` against `scene`.
VerificationResult VerifyPose(const PartModel& model, const Eigen::Isometry3d& X_SO, const SceneRangeImage& scene,
                              const VerificationParams& params = {});

// A quick free-space check of a raw (unrefined) pose hypothesis, to rank the many near-equal accumulator peaks a
// flat face gives (a plate seen face-on matches every flat region of the part at many rotations, and voting cannot
// tell them apart: the scene has no points where the model would have surface). Of every `stride`-th refine point,
// the predicted-visible ones are looked up at their own pixel: explained within tolerance_m, contradicted when the scene lies
// behind it (seen through), otherwise occluded or missing. Returns explained / (explained + contradicted), 0 when
// no point gives evidence.
double QuickInlierFraction(const PartModel& model, const Eigen::Isometry3d& X_SO, const SceneRangeImage& scene,
                           float tolerance_m, int stride, double max_incidence_deg = 75.0);

// The counts behind QuickInlierFraction: of every `stride`-th refine point predicted visible at X_SO, those the scene
// explains at their own pixel (within tolerance_m) and those it contradicts (the scene lies behind them: the sensor
// saw through where the pose puts surface).
struct PixelFit {
  int explained = 0;
  int contradicted = 0;
};
// explained_points (optional): the refine point indices explained, appended. in_view_S (optional): every predicted-
// visible point that falls into the image (S), whatever the scene has there, appended.
PixelFit FitAtOwnPixels(const PartModel& model, const Eigen::Isometry3d& X_SO, const SceneRangeImage& scene,
                        float tolerance_m, int stride, double max_incidence_deg = 75.0,
                        std::vector<int>* explained_points = nullptr,
                        std::vector<Eigen::Vector3f>* in_view_S = nullptr);

// Upper tail P(X >= k) of Binomial(n, p), computed in log space (exact sum).
double BinomialUpperTail(int k, int n, double p);

}  // namespace binpick
