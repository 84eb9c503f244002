#include "engine/recognition2d/planar_part_detector.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "engine/sim/synthetic_conveyor_image.h"

namespace binpick {
namespace {

constexpr double kDeg = M_PI / 180.0;

PlanarPartDetector MakeDetector(const PlanarShape& shape, PlanarDetectionParams params = {}) {
  auto t = PartTemplate2d::FromMesh(shape.mesh_O, 0.00025);
  EXPECT_TRUE(t.ok()) << t.status();
  auto d = PlanarPartDetector::Create(*t, params);
  EXPECT_TRUE(d.ok()) << d.status();
  return *d;
}

// Pose error of a detection against the truth in the robot plane: metres and radians (full 360 deg sense).
struct PoseError {
  double position_m;
  double yaw_rad;
};
PoseError ErrorOf(const PlanarDetection& d, const SyntheticPartTruth& t) {
  return {std::hypot(d.pose_W.x_m - t.pose_W.x_m, d.pose_W.y_m - t.pose_W.y_m),
          std::abs(WrapAngle(d.pose_W.yaw_rad - t.pose_W.yaw_rad))};
}

TEST(PlanarPartDetector, FindsTheLJointWithin1mmAnd1degIn47Of48LightingCases) {
  const PlanarShape l = MakeLPipeJointShape();
  PlanarDetectionParams params;
  params.roi_px = SyntheticConveyorParams{}.belt_px;
  const PlanarPartDetector detector = MakeDetector(l, params);
  const cv::Matx33d H_WI = SeedConveyorHomography();
  int ok = 0, total = 0;
  for (int lamps = 1; lamps <= 4; ++lamps) {
    for (TimeOfDay time : {TimeOfDay::kDay, TimeOfDay::kNoon, TimeOfDay::kNight}) {
      for (int k = 0; k < 4; ++k) {
        SyntheticConveyorParams sp;
        sp.lamps = lamps;
        sp.time_of_day = time;
        const uint32_t seed = 1000u * lamps + 100u * static_cast<uint32_t>(time) + k;
        auto img = RenderSyntheticConveyorImage(l, sp, seed);
        ASSERT_TRUE(img.ok()) << img.status();
        auto res = detector.Detect(img->gray, H_WI);
        ASSERT_TRUE(res.ok()) << res.status();
        ++total;
        if (res->detections.empty()) {
          ADD_FAILURE() << "no detection, lamps " << lamps << " " << TimeOfDayName(time) << " seed " << seed
                        << " verdict " << ImageVerdictName(res->quality.verdict);
          continue;
        }
        const PoseError e = ErrorOf(res->detections[0], img->parts[0]);
        const bool good = e.position_m <= 0.001 && e.yaw_rad <= 1.0 * kDeg;
        ok += good;
        if (!good) {
          ADD_FAILURE() << "lamps " << lamps << " " << TimeOfDayName(time) << " seed " << seed << ": error "
                        << e.position_m * 1e3 << " mm, " << e.yaw_rad / kDeg << " deg";
        }
      }
    }
  }
  EXPECT_GE(ok, 47) << ok << " / " << total;
}

TEST(PlanarPartDetector, RecoversFullOrientationAndMirrorForOtherShapes) {
  const cv::Matx33d H_WI = SeedConveyorHomography();
  for (const PlanarShape& shape : {MakeTBracketShape(), MakeNotchedWasherShape()}) {
    PlanarDetectionParams params;
    params.roi_px = SyntheticConveyorParams{}.belt_px;
    params.allow_mirrored = shape.chiral;
    const PlanarPartDetector detector = MakeDetector(shape, params);
    int good = 0, mirrored_seen = 0;
    for (uint32_t seed = 0; seed < 10; ++seed) {
      SyntheticConveyorParams sp;
      sp.allow_mirrored = shape.chiral;
      sp.lamps = 2;
      sp.time_of_day = TimeOfDay::kDay;
      auto img = RenderSyntheticConveyorImage(shape, sp, 500 + seed);
      ASSERT_TRUE(img.ok());
      auto res = detector.Detect(img->gray, H_WI);
      ASSERT_TRUE(res.ok());
      if (res->detections.empty()) {
        if (shape.chiral) ADD_FAILURE() << "no detection: " << shape.name << " seed " << seed;
        continue;
      }
      const PlanarDetection& d = res->detections[0];
      const PoseError e = ErrorOf(d, img->parts[0]);
      mirrored_seen += img->parts[0].mirrored;
      EXPECT_EQ(d.mirrored, img->parts[0].mirrored) << shape.name << " seed " << seed;
      EXPECT_LE(d.score, 1.0);
      // The washer's rotation is observable only from its 6 mm notch (about 5 px here): a looser yaw bound.
      const double yaw_tol = shape.chiral ? 1.0 * kDeg : 4.0 * kDeg;
      const bool pose_ok = e.position_m < 0.001 && e.yaw_rad < yaw_tol && d.mirrored == img->parts[0].mirrored;
      if (!pose_ok) {
        ADD_FAILURE() << shape.name << " seed " << seed << ": " << e.position_m * 1e3 << " mm, "
                      << e.yaw_rad / kDeg << " deg";
      }
      good += pose_ok;
      EXPECT_GT(d.score, 0.8);
    }
    // Known weakness: a washer only ~35 px wide in the far corner can lose its hole to smoothing (1 of 10 here).
    EXPECT_GE(good, shape.chiral ? 10 : 9) << shape.name;
    if (shape.chiral) {
      EXPECT_GT(mirrored_seen, 0);
    }
  }
}

TEST(PlanarPartDetector, ReportsOriginNotRectangleCentreAndSubPixelImagePose) {
  // The T-bracket's origin is far from its rectangle centre: the detection must report O.
  const PlanarShape t = MakeTBracketShape();
  const PlanarPartDetector detector = MakeDetector(t);
  SyntheticConveyorParams sp;
  auto img = RenderSyntheticConveyorImage(t, sp, 77);
  ASSERT_TRUE(img.ok());
  auto res = detector.Detect(img->gray, SeedConveyorHomography());
  ASSERT_TRUE(res.ok());
  ASSERT_EQ(res->detections.size(), 1u);
  const PlanarDetection& d = res->detections[0];
  EXPECT_LT(cv::norm(d.pose_I.p_I - img->parts[0].pose_I.p_I), 0.5);
  EXPECT_GT(cv::norm(cv::Point2d(d.rect_I.center) - img->parts[0].pose_I.p_I), 5.0);
  EXPECT_LT(std::abs(WrapAngle(d.pose_I.angle_rad - img->parts[0].pose_I.angle_rad)), 1 * kDeg);
  EXPECT_GT(res->timings.total_s, 0.0);
  EXPECT_GE(res->timings.total_s, res->timings.match_s);
}

TEST(PlanarPartDetector, FindsSeveralPartsAndRejectsOtherShapesWithAReason) {
  const cv::Matx33d H_WI = SeedConveyorHomography();
  PlanarDetectionParams params;
  params.roi_px = SyntheticConveyorParams{}.belt_px;
  const PlanarPartDetector l_detector = MakeDetector(MakeLPipeJointShape(), params);
  SyntheticConveyorParams sp;
  sp.num_parts = 3;
  auto ls = RenderSyntheticConveyorImage(MakeLPipeJointShape(), sp, 5);
  ASSERT_TRUE(ls.ok()) << ls.status();
  auto res = l_detector.Detect(ls->gray, H_WI);
  ASSERT_TRUE(res.ok());
  EXPECT_EQ(res->detections.size(), 3u);
  EXPECT_EQ(res->quality.verdict, ImageVerdict::kPartsFound);
  // Washers are not L joints: rejected (area or shape), with a message; they are part-sized objects on the belt, so
  // the verdict is not "no part" but "foreground that is not the part" (issue 17: NO_PARTS would stop the belt).
  auto washers = RenderSyntheticConveyorImage(MakeNotchedWasherShape(), sp, 5);
  ASSERT_TRUE(washers.ok());
  res = l_detector.Detect(washers->gray, H_WI);
  ASSERT_TRUE(res.ok());
  EXPECT_TRUE(res->detections.empty());
  EXPECT_EQ(res->quality.verdict, ImageVerdict::kForegroundNotParts);
  int shape_rejections = 0;
  for (const BlobRejection& r : res->rejections) {
    EXPECT_FALSE(r.message.empty());
    shape_rejections += r.reason == BlobRejectionReason::kAreaMismatch ||
                        r.reason == BlobRejectionReason::kUnknownObject ||
                        r.reason == BlobRejectionReason::kShapeMismatch ||
                        r.reason == BlobRejectionReason::kLowAgreement;
  }
  EXPECT_GE(shape_rejections, 3);
  // T-brackets have almost the L's area; the shape comparison must reject them.
  auto ts = RenderSyntheticConveyorImage(MakeTBracketShape(), sp, 9);
  ASSERT_TRUE(ts.ok());
  res = l_detector.Detect(ts->gray, H_WI);
  ASSERT_TRUE(res.ok());
  EXPECT_TRUE(res->detections.empty());
}

TEST(PlanarPartDetector, RejectsAPartCutByTheRoiBorder) {
  const PlanarShape l = MakeLPipeJointShape();
  SyntheticConveyorParams sp;
  auto img = RenderSyntheticConveyorImage(l, sp, 21);
  ASSERT_TRUE(img.ok());
  PlanarDetectionParams params;
  const cv::Point c = img->parts[0].pose_I.p_I;
  params.roi_px = cv::Rect(c.x, 40, 640 - c.x, 400);  // the ROI's left edge cuts through the part
  const PlanarPartDetector detector = MakeDetector(l, params);
  auto res = detector.Detect(img->gray, SeedConveyorHomography());
  ASSERT_TRUE(res.ok());
  EXPECT_TRUE(res->detections.empty());
  bool border = false;
  for (const BlobRejection& r : res->rejections) border |= r.reason == BlobRejectionReason::kTouchesBorder;
  EXPECT_TRUE(border);
}

TEST(PlanarPartDetector, TellsTooDarkFromNoPart) {
  const PlanarPartDetector detector = MakeDetector(MakeLPipeJointShape());
  const cv::Matx33d H_WI = SeedConveyorHomography();
  // Lens cap on: black with a little noise.
  cv::Mat dark(480, 640, CV_8UC1);
  cv::RNG rng(1);
  rng.fill(dark, cv::RNG::UNIFORM, 0, 4);
  auto res = detector.Detect(dark, H_WI);
  ASSERT_TRUE(res.ok());
  EXPECT_EQ(res->quality.verdict, ImageVerdict::kTooDark);
  EXPECT_LT(res->quality.contrast_levels, 12);
  // A well-lit empty belt (only lamp reflections): usable image, no part.
  SyntheticConveyorParams sp;
  sp.num_parts = 0;
  auto empty = RenderSyntheticConveyorImage(MakeLPipeJointShape(), sp, 4);
  ASSERT_TRUE(empty.ok());
  PlanarDetectionParams params;
  params.roi_px = sp.belt_px;
  res = MakeDetector(MakeLPipeJointShape(), params).Detect(empty->gray, H_WI);
  ASSERT_TRUE(res.ok());
  EXPECT_TRUE(res->detections.empty());
  EXPECT_EQ(res->quality.verdict, ImageVerdict::kNoPart);
  EXPECT_GT(res->quality.contrast_levels, 12);
}

TEST(PlanarPartDetector, FlattensUnevenIlluminationAtNightWithOneLamp) {
  const PlanarShape l = MakeLPipeJointShape();
  PlanarDetectionParams params;
  params.roi_px = SyntheticConveyorParams{}.belt_px;
  const PlanarPartDetector detector = MakeDetector(l, params);
  SyntheticConveyorParams sp;
  sp.lamps = 1;
  sp.time_of_day = TimeOfDay::kNight;
  int flattened = 0;
  for (uint32_t seed = 0; seed < 6; ++seed) {
    auto img = RenderSyntheticConveyorImage(l, sp, 900 + seed);
    ASSERT_TRUE(img.ok());
    auto res = detector.Detect(img->gray, SeedConveyorHomography());
    ASSERT_TRUE(res.ok());
    flattened += res->quality.background_flattened;
    EXPECT_GT(res->quality.illumination_unevenness, 0.0);
    EXPECT_GT(res->quality.noise_levels, 0.5);
    ASSERT_FALSE(res->detections.empty());
  }
  EXPECT_GT(flattened, 0);
}

TEST(PlanarPartDetector, RejectsBadImagesWithInvalidArgument) {
  const PlanarPartDetector detector = MakeDetector(MakeLPipeJointShape());
  const cv::Matx33d H_WI = SeedConveyorHomography();
  EXPECT_EQ(detector.Detect(cv::Mat(), H_WI).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(detector.Detect(cv::Mat(0, 640, CV_8UC1), H_WI).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(detector.Detect(cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(0)), H_WI).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(detector.Detect(cv::Mat(480, 640, CV_32F, cv::Scalar::all(0)), H_WI).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(detector.Detect(cv::Mat(480, 640, CV_8UC1, cv::Scalar::all(0)), cv::Matx33d::zeros()).status().code(),
            absl::StatusCode::kInvalidArgument);
  cv::Matx33d nan = H_WI;
  nan(0, 0) = std::nan("");
  EXPECT_EQ(detector.Detect(cv::Mat(480, 640, CV_8UC1, cv::Scalar::all(0)), nan).status().code(),
            absl::StatusCode::kInvalidArgument);
  PlanarDetectionParams params;
  params.roi_px = cv::Rect(700, 500, 50, 50);  // outside the image
  EXPECT_EQ(MakeDetector(MakeLPipeJointShape(), params).Detect(cv::Mat(480, 640, CV_8UC1), H_WI).status().code(),
            absl::StatusCode::kInvalidArgument);
  params = {};
  params.min_iou = 0;
  auto t = PartTemplate2d::FromMesh(MakeLPipeJointShape().mesh_O, 0.0005);
  EXPECT_EQ(PlanarPartDetector::Create(*t, params).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace binpick
