#include "engine/sim/synthetic_conveyor_image.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"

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
  const cv::Matx33d H_IW = H_WI.inv();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);

  // --- Place the parts in the robot plane; their outlines are projected into the image.
  double radius_m = 0;
  for (const auto& ring : shape.rings) {
    for (const cv::Point2d& p : ring) radius_m = std::max(radius_m, cv::norm(p));
  }
  SyntheticConveyorImage out;
  out.belt_roi_px = belt;
  std::vector<std::vector<std::vector<cv::Point2d>>> outlines_I;  // per part, rings in px
  std::vector<std::pair<cv::Point2d, double>> discs_I;             // per part: centre px, radius px
  for (int n = 0; n < params.num_parts; ++n) {
    bool placed = false;
    for (int attempt = 0; attempt < 200 && !placed; ++attempt) {
      const cv::Point2d c_I(belt.x + uni(rng) * belt.width, belt.y + uni(rng) * belt.height);
      absl::StatusOr<cv::Point2d> c_W = ApplyHomography(H_WI, c_I);
      if (!c_W.ok()) continue;
      SyntheticPartTruth truth;
      truth.pose_W = PlanePose2d{c_W->x, c_W->y, WrapAngle((uni(rng) * 2.0 - 1.0) * M_PI)};
      truth.mirrored = params.allow_mirrored && shape.chiral && uni(rng) < 0.5;
      const double c = std::cos(truth.pose_W.yaw_rad), s = std::sin(truth.pose_W.yaw_rad);
      std::vector<std::vector<cv::Point2d>> rings_I;
      bool inside = true;
      cv::Point2d lo(1e9, 1e9), hi(-1e9, -1e9);
      for (const auto& ring : shape.rings) {
        std::vector<cv::Point2d> ring_I;
        for (const cv::Point2d& p_O : ring) {
          const double y = truth.mirrored ? -p_O.y : p_O.y;
          const cv::Point2d p_W(c_W->x + c * p_O.x - s * y, c_W->y + s * p_O.x + c * y);
          absl::StatusOr<cv::Point2d> p_I = ApplyHomography(H_IW, p_W);
          if (!p_I.ok()) { inside = false; break; }
          ring_I.push_back(*p_I);
          lo = cv::Point2d(std::min(lo.x, p_I->x), std::min(lo.y, p_I->y));
          hi = cv::Point2d(std::max(hi.x, p_I->x), std::max(hi.y, p_I->y));
        }
        rings_I.push_back(std::move(ring_I));
      }
      const double margin = 4.0;
      if (!inside || lo.x < belt.x + margin || lo.y < belt.y + margin || hi.x > belt.br().x - 1 - margin ||
          hi.y > belt.br().y - 1 - margin) {
        continue;
      }
      const cv::Point2d centre_I = 0.5 * (lo + hi);
      const double r_I = 0.5 * cv::norm(hi - lo);
      bool overlaps = false;
      for (const auto& [other, r] : discs_I) overlaps |= cv::norm(other - centre_I) < r + r_I + 4.0;
      if (overlaps) continue;
      absl::StatusOr<ImagePose2d> pose_I = MapPlanePoseToImage(H_WI, truth.pose_W);
      if (!pose_I.ok()) continue;
      truth.pose_I = *pose_I;
      out.parts.push_back(truth);
      outlines_I.push_back(std::move(rings_I));
      discs_I.emplace_back(centre_I, r_I);
      placed = true;
    }
    if (!placed) {
      return absl::InvalidArgumentError(absl::StrCat("could not place part ", n + 1, " of ", params.num_parts,
                                                     " on the belt without overlap"));
    }
  }

  // --- Part coverage (0..1), anti-aliased by supersampling each part's bounding box.
  cv::Mat coverage = cv::Mat::zeros(params.size_px, CV_32F);
  for (const auto& rings_I : outlines_I) {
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
    cv::fillPoly(ss, rings_ss, cv::Scalar(255), cv::LINE_8, kFillShift);
    cv::Mat small;
    cv::resize(ss, small, box.size(), 0, 0, cv::INTER_AREA);
    cv::Mat roi = coverage(box);
    small.convertTo(roi, CV_32F, 1.0 / 255.0);
  }

  // --- Scene radiance: belt (dark, faint weave), rails (bright metal), part (white PVC) under the lighting.
  const Lighting light = MakeLighting(params.lamps, params.time_of_day, rng);
  const double weave_phase = uni(rng) * 2 * M_PI;
  const double belt_albedo = 0.16 + 0.04 * uni(rng), part_albedo = 0.70 + 0.1 * uni(rng), rail_albedo = 0.6;
  const double W = params.size_px.width, Hh = params.size_px.height;
  cv::Mat radiance(params.size_px, CV_32F);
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
        const double weave = 1.0 + 0.05 * std::sin(0.9 * u + weave_phase) * std::sin(0.7 * v);
        albedo = belt_albedo * weave * (1 - cov[u]) + part_albedo * cov[u];
      } else {
        albedo = rail_albedo * (1.0 + 0.1 * std::sin(0.05 * u));
      }
      row[u] = static_cast<float>(kExposure * albedo * irradiance);
    }
  }
  // Specular highlights: elongated glints on the parts and lamp reflections on the belt (off the parts).
  const auto add_glint = [&](cv::Point2d c, double length, double width, double angle, double amplitude,
                             const cv::Mat* only_where) {
    const int r = static_cast<int>(std::ceil(2.5 * length));
    const double ca = std::cos(angle), sa = std::sin(angle);
    for (int v = std::max(0, static_cast<int>(c.y) - r); v < std::min(radiance.rows, static_cast<int>(c.y) + r); ++v) {
      float* row = radiance.ptr<float>(v);
      for (int u = std::max(0, static_cast<int>(c.x) - r); u < std::min(radiance.cols, static_cast<int>(c.x) + r); ++u) {
        const double du = u - c.x, dv = v - c.y;
        const double a = (ca * du + sa * dv) / length, b = (-sa * du + ca * dv) / width;
        const double weight = only_where ? only_where->at<float>(v, u) : 1.0;
        row[u] += static_cast<float>(weight * amplitude * std::exp(-0.5 * (a * a + b * b)));
      }
    }
  };
  for (size_t p = 0; p < out.parts.size(); ++p) {
    const int glints = 1 + static_cast<int>(uni(rng) * 2);
    for (int g = 0; g < glints; ++g) {
      const cv::Point2d c = out.parts[p].pose_I.p_I +
                            cv::Point2d((uni(rng) - 0.5) * discs_I[p].second, (uni(rng) - 0.5) * discs_I[p].second);
      add_glint(c, 6 + 6 * uni(rng), 2 + 2 * uni(rng), uni(rng) * M_PI, light.part_glare * (0.5 + 0.5 * uni(rng)),
                &coverage);
    }
  }
  for (int g = 0; g < params.belt_highlights; ++g) {
    for (int attempt = 0; attempt < 20; ++attempt) {
      const cv::Point2d c(belt.x + uni(rng) * belt.width, belt.y + uni(rng) * belt.height);
      const double length = 10 + 15 * uni(rng);
      bool near_part = false;
      for (const auto& [centre, r] : discs_I) near_part |= cv::norm(c - centre) < r + 2.5 * length + 4;
      if (near_part) continue;
      // A lamp reflection: up to the brightness of the part, so a blob may form (the detector must reject it).
      add_glint(c, length, 2 + 3 * uni(rng), uni(rng) * M_PI,
                kExposure * part_albedo * (light.lamp_level + light.ambient) * (0.3 + 0.7 * uni(rng)), nullptr);
      break;
    }
  }
  // Camera: slight optical blur, then shot + read noise, 8-bit quantisation with saturation.
  cv::GaussianBlur(radiance, radiance, cv::Size(5, 5), 0.7);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  out.gray.create(params.size_px, CV_8UC1);
  for (int v = 0; v < radiance.rows; ++v) {
    const float* row = radiance.ptr<float>(v);
    uchar* o = out.gray.ptr<uchar>(v);
    for (int u = 0; u < radiance.cols; ++u) {
      const double level = row[u];
      const double sigma = std::sqrt(light.read_noise * light.read_noise +
                                     light.gain_noise * light.gain_noise * std::max(0.0, level));
      o[u] = cv::saturate_cast<uchar>(level + sigma * normal(rng));
    }
  }
  return out;
}

}  // namespace binpick
