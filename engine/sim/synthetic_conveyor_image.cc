#include "engine/sim/synthetic_conveyor_image.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "engine/geometry/angles.h"

namespace binpick {
namespace {

constexpr int kSuper = 4;       // supersampling factor of the part coverage
constexpr int kFillShift = 4;   // fixed-point bits for fillPoly
constexpr double kExposure = 170.0;  // gray level of a white (albedo 1) surface under unit irradiance

struct Lighting {
  double lamp_level;     // irradiance of the lamps at the belt centre
  double lamp_slope_u;   // relative change of the lamp irradiance per image width (uneven with few lamps)
  double lamp_slope_v;
  double ambient;        // daylight irradiance
  double ambient_slope_v;  // window gradient, relative per image height
  double read_noise;     // gray levels
  double gain_noise;     // shot-noise factor (sigma = gain_noise * sqrt(level))
  double part_glare;     // amplitude of specular highlights on the part, gray levels
};

Lighting MakeLighting(int lamps, TimeOfDay time, std::mt19937& rng) {
  std::uniform_real_distribution<double> jitter(0.9, 1.1);
  Lighting l;
  l.lamp_level = 0.25 * lamps * jitter(rng);
  // With fewer lamps the light comes from one side: a stronger gradient across the belt.
  const double side = std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
  l.lamp_slope_u = side * (0.9 / (lamps + 0.5));
  l.lamp_slope_v = std::uniform_real_distribution<double>(-0.25, 0.25)(rng);
  switch (time) {
    case TimeOfDay::kDay: l.ambient = 0.35 * jitter(rng); l.ambient_slope_v = 0.5; break;
    case TimeOfDay::kNoon: l.ambient = 0.55 * jitter(rng); l.ambient_slope_v = 0.3; break;
    case TimeOfDay::kNight: l.ambient = 0.0; l.ambient_slope_v = 0.0; break;
  }
  const double irradiance = l.lamp_level + l.ambient;
  // Darker scenes: the camera's gain is up, so noise grows relative to the signal.
  l.read_noise = 1.0 + 1.5 / std::max(0.2, irradiance);
  l.gain_noise = 0.35;
  l.part_glare = (time == TimeOfDay::kNoon ? 90.0 : 60.0) * std::min(1.0, irradiance);
  return l;
}

// Reflectances of the scene, drawn once per image.
struct Albedos {
  double weave_phase;  // of the belt's weave pattern, radians
  double belt, part, rail;
};

// Coverage (0..1) of every image pixel by the filled shapes (each a set of rings, px), anti-aliased by
// supersampling each shape's bounding box; overlapping shapes unite. A shape's rings fill even-odd (a part's
// holes) or, with `unite`, one by one (a debris piece's overlapping quads).
cv::Mat ShapeCoverage(const std::vector<const std::vector<std::vector<cv::Point2d>>*>& shapes, bool unite,
                      const cv::Size& size_px) {
  const cv::Rect image_rect(0, 0, size_px.width, size_px.height);
  cv::Mat coverage = cv::Mat::zeros(size_px, CV_32F);
  for (const std::vector<std::vector<cv::Point2d>>* shape : shapes) {
    const auto& rings_I = *shape;
    cv::Point2d lo(1e9, 1e9), hi(-1e9, -1e9);
    for (const auto& ring : rings_I) {
      for (const cv::Point2d& p : ring) {
        lo = cv::Point2d(std::min(lo.x, p.x), std::min(lo.y, p.y));
        hi = cv::Point2d(std::max(hi.x, p.x), std::max(hi.y, p.y));
      }
    }
    const cv::Rect box = cv::Rect(cv::Point(static_cast<int>(std::floor(lo.x)) - 2,
                                            static_cast<int>(std::floor(lo.y)) - 2),
                                  cv::Point(static_cast<int>(std::ceil(hi.x)) + 3,
                                            static_cast<int>(std::ceil(hi.y)) + 3)) & image_rect;
    if (box.area() <= 0) continue;
    cv::Mat ss = cv::Mat::zeros(box.height * kSuper, box.width * kSuper, CV_8UC1);
    std::vector<std::vector<cv::Point>> rings_ss;
    for (const auto& ring : rings_I) {
      std::vector<cv::Point> r;
      for (const cv::Point2d& p : ring) {
        // Image px centre i covers [i - 0.5, i + 0.5]; supersampled centre j covers the same in 1/kSuper steps.
        const cv::Point2d q = (p - cv::Point2d(box.x, box.y) + cv::Point2d(0.5, 0.5)) * kSuper - cv::Point2d(0.5, 0.5);
        r.emplace_back(cvRound(q.x * (1 << kFillShift)), cvRound(q.y * (1 << kFillShift)));
      }
      rings_ss.push_back(std::move(r));
    }
    if (!unite) {
      cv::fillPoly(ss, rings_ss, cv::Scalar(255), cv::LINE_8, kFillShift);
    } else {
      for (const auto& r : rings_ss) cv::fillPoly(ss, std::vector<std::vector<cv::Point>>{r}, cv::Scalar(255), cv::LINE_8, kFillShift);
    }
    cv::Mat small, small_f;
    cv::resize(ss, small, box.size(), 0, 0, cv::INTER_AREA);
    small.convertTo(small_f, CV_32F, 1.0 / 255.0);
    cv::Mat roi = coverage(box);
    cv::max(roi, small_f, roi);
  }
  return coverage;
}

cv::Mat PartCoverage(const std::vector<PlacedConveyorPart>& parts, const cv::Size& size_px) {
  std::vector<const std::vector<std::vector<cv::Point2d>>*> shapes;
  for (const PlacedConveyorPart& part : parts) shapes.push_back(&part.rings_I);
  return ShapeCoverage(shapes, false, size_px);
}

// Coverage of the debris pieces that are dark (dirt) or bright (lint).
cv::Mat DebrisCoverage(const std::vector<DebrisPiece>& debris, bool dark, const cv::Size& size_px) {
  std::vector<const std::vector<std::vector<cv::Point2d>>*> shapes;
  for (const DebrisPiece& piece : debris) {
    if (piece.dark == dark) shapes.push_back(&piece.polygons_I);
  }
  return ShapeCoverage(shapes, true, size_px);
}

// Scene radiance: belt (dark, faint weave), rails (bright metal), part (white PVC) under the lighting.
// `dirt` (CV_32F coverage of dark specks, or empty) darkens the part under it to 30 %.
cv::Mat SceneRadiance(const cv::Size& size_px, const cv::Rect& belt, const cv::Mat& coverage, const cv::Mat& dirt,
                      const Lighting& light, const Albedos& albedo_of) {
  const double W = size_px.width, Hh = size_px.height;
  cv::Mat radiance(size_px, CV_32F);
  for (int v = 0; v < radiance.rows; ++v) {
    float* row = radiance.ptr<float>(v);
    const float* cov = coverage.ptr<float>(v);
    const bool in_belt_rows = v >= belt.y && v < belt.br().y;
    for (int u = 0; u < radiance.cols; ++u) {
      const double x = u / W - 0.5, y = v / Hh - 0.5;
      const double vignette = 1.0 - 0.35 * (x * x + y * y);
      const double lamp = light.lamp_level * std::max(0.05, 1.0 + light.lamp_slope_u * 2 * x + light.lamp_slope_v * 2 * y);
      const double ambient = light.ambient * (1.0 + light.ambient_slope_v * 2 * y);
      const double irradiance = (lamp + ambient) * vignette;
      double albedo;
      if (in_belt_rows && u >= belt.x && u < belt.br().x) {
        const double weave = 1.0 + 0.05 * std::sin(0.9 * u + albedo_of.weave_phase) * std::sin(0.7 * v);
        albedo = albedo_of.belt * weave * (1 - cov[u]) + albedo_of.part * cov[u];
        if (!dirt.empty()) albedo *= 1.0 - 0.7 * dirt.at<float>(v, u);
      } else {
        albedo = albedo_of.rail * (1.0 + 0.1 * std::sin(0.05 * u));
      }
      row[u] = static_cast<float>(kExposure * albedo * irradiance);
    }
  }
  return radiance;
}

// Adds an elongated Gaussian glint centred at c (px; length and width sigmas in px, angle from +u) of `amplitude`
// gray levels to *radiance, weighted by only_where (CV_32F, same size) when given.
void AddGlint(cv::Mat* radiance, cv::Point2d c, double length, double width, double angle, double amplitude,
              const cv::Mat* only_where) {
  const int r = static_cast<int>(std::ceil(2.5 * length));
  const double ca = std::cos(angle), sa = std::sin(angle);
  for (int v = std::max(0, static_cast<int>(c.y) - r); v < std::min(radiance->rows, static_cast<int>(c.y) + r); ++v) {
    float* row = radiance->ptr<float>(v);
    for (int u = std::max(0, static_cast<int>(c.x) - r); u < std::min(radiance->cols, static_cast<int>(c.x) + r); ++u) {
      const double du = u - c.x, dv = v - c.y;
      const double a = (ca * du + sa * dv) / length, b = (-sa * du + ca * dv) / width;
      const double weight = only_where ? only_where->at<float>(v, u) : 1.0;
      row[u] += static_cast<float>(weight * amplitude * std::exp(-0.5 * (a * a + b * b)));
    }
  }
}

// Specular highlights: elongated glints on the parts, and belt_highlights lamp reflections on the belt kept off the
// parts (up to the brightness of the part, so a blob may form: the detector must reject it).
void AddHighlights(const std::vector<PlacedConveyorPart>& parts, const cv::Mat& coverage, const cv::Rect& belt,
                   int belt_highlights, const Lighting& light, double part_albedo, std::mt19937& rng,
                   cv::Mat* radiance) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (const PlacedConveyorPart& part : parts) {
    const int glints = 1 + static_cast<int>(uni(rng) * 2);
    for (int g = 0; g < glints; ++g) {
      const cv::Point2d c = part.truth.pose_I.p_I +
                            cv::Point2d((uni(rng) - 0.5) * part.radius_px, (uni(rng) - 0.5) * part.radius_px);
      AddGlint(radiance, c, 6 + 6 * uni(rng), 2 + 2 * uni(rng), uni(rng) * kPi,
               light.part_glare * (0.5 + 0.5 * uni(rng)), &coverage);
    }
  }
  for (int g = 0; g < belt_highlights; ++g) {
    for (int attempt = 0; attempt < 20; ++attempt) {
      const cv::Point2d c(belt.x + uni(rng) * belt.width, belt.y + uni(rng) * belt.height);
      const double length = 10 + 15 * uni(rng);
      bool near_part = false;
      for (const PlacedConveyorPart& part : parts) {
        near_part |= cv::norm(c - part.centre_I) < part.radius_px + 2.5 * length + 4;
      }
      if (near_part) continue;
      AddGlint(radiance, c, length, 2 + 3 * uni(rng), uni(rng) * kPi,
               kExposure * part_albedo * (light.lamp_level + light.ambient) * (0.3 + 0.7 * uni(rng)), nullptr);
      break;
    }
  }
}

// Camera: slight optical blur, then shot + read noise, 8-bit quantisation with saturation. Blurs *radiance.
cv::Mat CameraImage(cv::Mat* radiance, const Lighting& light, std::mt19937& rng) {
  cv::GaussianBlur(*radiance, *radiance, cv::Size(5, 5), 0.7);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  cv::Mat gray(radiance->size(), CV_8UC1);
  for (int v = 0; v < radiance->rows; ++v) {
    const float* row = radiance->ptr<float>(v);
    uchar* o = gray.ptr<uchar>(v);
    for (int u = 0; u < radiance->cols; ++u) {
      const double level = row[u];
      const double sigma = std::sqrt(light.read_noise * light.read_noise +
                                     light.gain_noise * light.gain_noise * std::max(0.0, level));
      o[u] = cv::saturate_cast<uchar>(level + sigma * normal(rng));
    }
  }
  return gray;
}

}  // namespace

const char* TimeOfDayName(TimeOfDay time) {
  switch (time) {
    case TimeOfDay::kDay: return "day";
    case TimeOfDay::kNoon: return "noon";
    case TimeOfDay::kNight: return "night";
  }
  return "?";
}

cv::Matx33d SeedConveyorHomography() {
  // Seed Table III (pixel -> robot mm), upper-left Y corrected to -188.2 mm (see homography_test.cc).
  const std::vector<PlanePointPair> pairs = {
      {{181, 140}, {0.4032, -0.1882}}, {{329, 127}, {0.4013, -0.0161}},
      {{187, 233}, {0.5098, -0.1882}}, {{336, 222}, {0.5025, -0.0161}}};
  absl::StatusOr<HomographyFit> fit = SolveHomography(pairs);
  return fit.ok() ? fit->H_WI : cv::Matx33d::eye();  // the constant pairs are valid: never the fallback
}

absl::StatusOr<SyntheticConveyorImage> RenderSyntheticConveyorImage(const PlanarShape& shape,
                                                                    const SyntheticConveyorParams& params,
                                                                    uint32_t seed) {
  if (params.lamps < 1 || params.lamps > 4) return absl::InvalidArgumentError("lamps must be 1..4");
  if (params.size_px.width < 64 || params.size_px.height < 64) {
    return absl::InvalidArgumentError("synthetic image must be at least 64 x 64 px");
  }
  const cv::Rect image_rect(0, 0, params.size_px.width, params.size_px.height);
  const cv::Rect belt = params.belt_px & image_rect;
  if (belt.width < 32 || belt.height < 32) return absl::InvalidArgumentError("belt lies outside the image");
  if (shape.rings.empty() || shape.rings[0].size() < 3) return absl::InvalidArgumentError("shape has no outline");
  if (params.num_parts < 0) return absl::InvalidArgumentError("num_parts must be >= 0");
  const cv::Matx33d H_WI = params.H_WI == cv::Matx33d::eye() ? SeedConveyorHomography() : params.H_WI;
  if (std::abs(cv::determinant(H_WI)) < 1e-300) return absl::InvalidArgumentError("H_WI is singular");
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);

  // The parts are placed in the robot plane; their outlines are projected into the image.
  absl::StatusOr<std::vector<PlacedConveyorPart>> parts =
      PlaceConveyorParts(shape, params.num_parts, params.allow_mirrored, belt, H_WI, rng);
  if (!parts.ok()) return parts.status();
  SyntheticConveyorImage out;
  out.belt_roi_px = belt;
  std::mt19937 conditions_rng(seed ^ 0x9e3779b9u);
  if (absl::Status s = PlaceConveyorConditions(shape, params.conditions, params.allow_mirrored, belt, H_WI,
                                               conditions_rng, &*parts);
      !s.ok()) {
    return s;
  }
  for (const PlacedConveyorPart& part : *parts) out.parts.push_back(part.truth);
  out.debris = MakeConveyorDebris(*parts, params.debris, belt, H_WI, conditions_rng);
  cv::Mat coverage = PartCoverage(*parts, params.size_px);
  cv::Mat dirt;
  if (!out.debris.empty()) {
    cv::max(coverage, DebrisCoverage(out.debris, false, params.size_px), coverage);
    dirt = DebrisCoverage(out.debris, true, params.size_px);
  }

  const Lighting light = MakeLighting(params.lamps, params.time_of_day, rng);
  Albedos albedos;
  albedos.weave_phase = uni(rng) * 2 * kPi;
  albedos.belt = 0.16 + 0.04 * uni(rng);
  albedos.part = 0.70 + 0.1 * uni(rng);
  albedos.rail = 0.6;
  cv::Mat radiance = SceneRadiance(params.size_px, belt, coverage, dirt, light, albedos);
  AddHighlights(*parts, coverage, belt, params.belt_highlights, light, albedos.part, rng, &radiance);
  out.gray = CameraImage(&radiance, light, rng);
  return out;
}

}  // namespace binpick
