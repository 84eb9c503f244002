// The 2D pick path end to end: calibrate a cell from the seed's point pairs, send synthetic conveyor images
// through the real client to the real binpickd, compare the answers with ground truth.

#include <cmath>

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include "clients/cpp/pick_commands.h"
#include "engine/sim/planar_part_shapes.h"
#include "engine/sim/synthetic_conveyor_image.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;

std::string Png(const cv::Mat& gray) {
  std::vector<uchar> buf;
  cv::imencode(".png", gray, buf);
  return std::string(buf.begin(), buf.end());
}

double YawOf(const v1::Pose& pose) {
  const Eigen::Quaterniond q(pose.quaternion_wxyz(0), pose.quaternion_wxyz(1), pose.quaternion_wxyz(2),
                             pose.quaternion_wxyz(3));
  const Eigen::Vector3d x_W = q * Eigen::Vector3d::UnitX();
  return std::atan2(x_W.y(), x_W.x());
}

class Pick2dE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(server_.ok()) << server_.log();
    client::Client c = server_.NewClient();
    v1::CreatePartRequest cp;
    cp.set_part_id("l-joint");
    *cp.mutable_part() = DemoPart();
    v1::Part part;
    ASSERT_TRUE(c.parts().CreatePart(c.NewContext().get(), cp, &part).ok());
    for (const char* id : {"belt", "uncalibrated"}) {
      v1::CreateCellRequest cc;
      cc.set_cell_id(id);
      cc.mutable_cell()->set_default_part("parts/l-joint");
      v1::ImageRect* roi = cc.mutable_cell()->mutable_roi()->mutable_image_rect();
      roi->set_y_px(40);
      roi->set_width_px(640);
      roi->set_height_px(400);
      v1::Cell cell;
      ASSERT_TRUE(c.cells().CreateCell(c.NewContext().get(), cc, &cell).ok());
      if (std::string(id) == "belt") belt_token_ = cell.token();
    }
    auto pairs = client::ReadPixelPairsCsv(DemoFile("seed_table3_pairs.csv"));
    ASSERT_TRUE(pairs.ok()) << pairs.status();
    v1::SolveHomographyRequest sh;
    sh.set_parent("cells/belt");
    sh.set_calibration_id("seed");
    for (const auto& p : *pairs) *sh.add_pairs() = p;
    v1::Calibration calibration;
    const grpc::Status s = c.calibrations().SolveHomography(c.NewContext().get(), sh, &calibration);
    ASSERT_TRUE(s.ok()) << s.error_message();
    ASSERT_TRUE(calibration.active());
    ASSERT_LT(calibration.rms_mm(), 1e-3);  // 4 pairs: exact up to rounding
  }

  grpc::Status Pick(const std::string& cell, const std::string& image_bytes, v1::PlanPicksResponse* reply,
                    bool debug = false) {
    client::Client c = server_.NewClient(belt_token_);
    v1::PlanPicksRequest req;
    req.set_cell(cell);
    req.mutable_image()->set_data(image_bytes);
    req.set_debug_png(debug);
    return c.picks().PlanPicks(c.NewContext().get(), req, reply);
  }

  TempDir dir_;
  BinpickdProcess server_{dir_.file("binpick.db")};
  std::string belt_token_;
};

TEST_F(Pick2dE2E, FindsEveryPartWithin1mmAnd1DegInRobotCoordinatesUnderEveryLight) {
  const PlanarShape shape = MakeLPipeJointShape();
  int checked = 0;
  for (int lamps : {4, 1}) {
    for (TimeOfDay time : {TimeOfDay::kNoon, TimeOfDay::kNight}) {
      SyntheticConveyorParams params;
      params.lamps = lamps;
      params.time_of_day = time;
      params.num_parts = 2;
      auto image = RenderSyntheticConveyorImage(shape, params, 100 + lamps * 3 + static_cast<int>(time));
      ASSERT_TRUE(image.ok()) << image.status();
      v1::PlanPicksResponse reply;
      const grpc::Status s = Pick("cells/belt", Png(image->gray), &reply, /*debug=*/true);
      ASSERT_TRUE(s.ok()) << s.error_message();
      EXPECT_EQ(reply.status(), v1::PICK_STATUS_GRASPS_FOUND);
      ASSERT_EQ(reply.detections_size(), 2) << lamps << " lamps, time " << static_cast<int>(time);
      EXPECT_EQ(reply.calibration(), "cells/belt/calibrations/seed");
      EXPECT_EQ(reply.grasps_size(), 2 * 2);  // per part: the two arm ends on the face that is up
      EXPECT_FALSE(reply.debug_png().empty());
      for (const v1::Grasp& g : reply.grasps()) {  // two parts: each grasp survives picking the other one
        ASSERT_EQ(g.independent_of_detections_size(), 1);
        EXPECT_EQ(g.independent_of_detections(0), 1 - g.detection_id());
        EXPECT_LE(g.tilt_deg(), 30.0);
      }
      for (const SyntheticPartTruth& truth : image->parts) {
        double best_mm = 1e9, yaw_err_deg = 1e9;
        for (const v1::Detection& d : reply.detections()) {
          const double dx = d.x_wo().position_m(0) - truth.pose_W.x_m, dy = d.x_wo().position_m(1) - truth.pose_W.y_m;
          const double mm = 1e3 * std::hypot(dx, dy);
          if (mm < best_mm) {
            best_mm = mm;
            yaw_err_deg = std::abs(WrapAngle(YawOf(d.x_wo()) - truth.pose_W.yaw_rad)) * 180.0 / M_PI;
          }
        }
        EXPECT_LT(best_mm, 1.0);
        EXPECT_LT(yaw_err_deg, 1.0);
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 8);
}

TEST_F(Pick2dE2E, TellsAnEmptyBeltFromADarkOne) {
  cv::Mat belt(480, 640, CV_8UC1, cv::Scalar(90));
  cv::randn(belt, 90, 4);
  v1::PlanPicksResponse empty;
  ASSERT_TRUE(Pick("cells/belt", Png(belt), &empty).ok());
  EXPECT_EQ(empty.detections_size(), 0);
  EXPECT_EQ(empty.grasps_size(), 0);
  EXPECT_EQ(empty.status(), v1::PICK_STATUS_NO_PARTS);
  cv::Mat dark(480, 640, CV_8UC1, cv::Scalar(2));
  v1::PlanPicksResponse poor;
  ASSERT_TRUE(Pick("cells/belt", Png(dark), &poor).ok());
  EXPECT_EQ(poor.status(), v1::PICK_STATUS_POOR_IMAGE);
  EXPECT_EQ(poor.image_quality().verdict(), "TOO_DARK");
}

TEST_F(Pick2dE2E, BadImagesAndMissingCalibrationGetClearErrorsAndStoreNothing) {
  const std::string before = DatabaseFingerprint(dir_.file("binpick.db"));
  v1::PlanPicksResponse reply;
  cv::Mat ok_image(480, 640, CV_8UC1, cv::Scalar(80));
  const std::string png = Png(ok_image);
  EXPECT_EQ(Pick("cells/belt", "", &reply).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(Pick("cells/belt", png.substr(0, png.size() / 2), &reply).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(Pick("cells/belt", "GIF89a not an image we read", &reply).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  client::Client admin = server_.NewClient();
  {
    v1::PlanPicksRequest req;
    req.set_cell("cells/belt");
    req.mutable_image()->set_data(std::string(100, 'x'));
    req.mutable_image()->set_encoding(v1::IMAGE_ENCODING_GRAY8);
    req.mutable_image()->set_width_px(640);
    req.mutable_image()->set_height_px(480);
    EXPECT_EQ(admin.picks().PlanPicks(admin.NewContext().get(), req, &reply).error_code(),
              grpc::StatusCode::INVALID_ARGUMENT)
        << "zero-size / wrong-size raw image";
  }
  {
    v1::PlanPicksRequest req;
    req.set_cell("cells/uncalibrated");
    req.mutable_image()->set_data(png);
    const grpc::Status s = admin.picks().PlanPicks(admin.NewContext().get(), req, &reply);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
    EXPECT_NE(s.error_message().find("binpick calibrate homography"), std::string::npos) << s.error_message();
  }
  // The belt's token may not pick for another cell.
  EXPECT_EQ(Pick("cells/uncalibrated", png, &reply).error_code(), grpc::StatusCode::PERMISSION_DENIED);
  // Degenerate calibration input: three of four points on one line, fewer than 4, NaN.
  for (int variant = 0; variant < 3; ++variant) {
    v1::SolveHomographyRequest sh;
    sh.set_parent("cells/uncalibrated");
    sh.set_calibration_id("bad");
    const double pts[4][4] = {{0, 0, 0, 0}, {100, 0, 10, 0}, {200, 0, 20, 0}, {0, 100, 0, 10}};
    for (int i = 0; i < (variant == 1 ? 3 : 4); ++i) {
      v1::PixelToPlanePair* p = sh.add_pairs();
      p->set_u_px(pts[i][0]);
      p->set_v_px(pts[i][1]);
      p->set_x_mm(variant == 2 && i == 3 ? NAN : pts[i][2]);
      p->set_y_mm(pts[i][3]);
    }
    v1::Calibration out;
    EXPECT_EQ(admin.calibrations().SolveHomography(admin.NewContext().get(), sh, &out).error_code(),
              grpc::StatusCode::INVALID_ARGUMENT)
        << "variant " << variant;
  }
  EXPECT_EQ(DatabaseFingerprint(dir_.file("binpick.db")), before);
}

TEST_F(Pick2dE2E, AFailedGraspIsAvoidedOnTheNextScanAndCountedInTheStats) {
  SyntheticConveyorParams params;
  params.num_parts = 1;
  auto image = RenderSyntheticConveyorImage(MakeLPipeJointShape(), params, 5);
  ASSERT_TRUE(image.ok());
  const std::string png = Png(image->gray);
  v1::PlanPicksResponse first;
  ASSERT_TRUE(Pick("cells/belt", png, &first).ok());
  ASSERT_EQ(first.grasps_size(), 2);
  const v1::Grasp failed = first.grasps(0);

  client::Client c = server_.NewClient(belt_token_);
  v1::ReportPickOutcomeRequest report;
  report.set_cell("cells/belt");
  report.set_part("parts/l-joint");
  report.set_grasp_point(failed.grasp_point());
  *report.mutable_x_wt() = failed.x_wt();
  report.set_success(false);
  report.set_reason("empty gripper");
  v1::ReportPickOutcomeResponse ack;
  ASSERT_TRUE(c.picks().ReportPickOutcome(c.NewContext().get(), report, &ack).ok());
  report.set_success(true);
  report.set_grasp_point(first.grasps(1).grasp_point());
  *report.mutable_x_wt() = first.grasps(1).x_wt();
  ASSERT_TRUE(c.picks().ReportPickOutcome(c.NewContext().get(), report, &ack).ok());

  v1::PlanPicksResponse second;
  ASSERT_TRUE(Pick("cells/belt", png, &second).ok());
  ASSERT_EQ(second.grasps_size(), 1) << "the failed grasp is not offered again";
  EXPECT_NE(second.grasps(0).grasp_point(), failed.grasp_point());
  bool rejected = false;
  for (const v1::Rejection& r : second.rejections()) {
    rejected |= r.reason() == v1::REJECTION_REASON_RECENTLY_FAILED && r.grasp_point() == failed.grasp_point();
  }
  EXPECT_TRUE(rejected);

  v1::GetPickStatsRequest stats_req;
  stats_req.set_cell("cells/belt");
  v1::PickStats stats;
  ASSERT_TRUE(c.picks().GetPickStats(c.NewContext().get(), stats_req, &stats).ok());
  EXPECT_EQ(stats.attempts(), 2);
  EXPECT_EQ(stats.successes(), 1);
  EXPECT_DOUBLE_EQ(stats.success_rate(), 0.5);
  // Another cell's stats are not readable with this token, and it cannot report for another cell.
  stats_req.set_cell("cells/uncalibrated");
  EXPECT_EQ(c.picks().GetPickStats(c.NewContext().get(), stats_req, &stats).error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  report.set_cell("cells/uncalibrated");
  EXPECT_EQ(c.picks().ReportPickOutcome(c.NewContext().get(), report, &ack).error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
}

}  // namespace
}  // namespace binpick::testing
