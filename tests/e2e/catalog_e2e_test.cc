// End to end over real gRPC: binpickd on loopback with a temporary database, called with the real client.

#include <set>

#include <gtest/gtest.h>

#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;

class CatalogE2E : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(server_.ok()) << server_.log(); }
  TempDir dir_;
  BinpickdProcess server_{dir_.file("binpick.db")};
};

TEST_F(CatalogE2E, PartCreateGetListUpdateDelete) {
  client::Client c = server_.NewClient();
  v1::CreatePartRequest create;
  create.set_part_id("l-joint");
  *create.mutable_part() = DemoPart();
  v1::Part created;
  ASSERT_TRUE(c.parts().CreatePart(c.NewContext().get(), create, &created).ok());
  EXPECT_EQ(created.name(), "parts/l-joint");
  EXPECT_EQ(created.revision(), 1);
  EXPECT_EQ(created.mesh().info().triangle_count(), 24);
  EXPECT_NEAR(created.mesh().info().diameter_m(), 0.101, 0.001);  // mm converted to metres
  EXPECT_EQ(created.grasp_points_size(), 12);
  EXPECT_TRUE(created.mesh().data().empty());

  v1::GetPartRequest get;
  get.set_name("parts/l-joint");
  v1::Part got;
  ASSERT_TRUE(c.parts().GetPart(c.NewContext().get(), get, &got).ok());
  EXPECT_EQ(got.mesh().data(), create.part().mesh().data()) << "Get (FULL) returns the uploaded bytes";
  EXPECT_EQ(got.grasp_points(0).name(), "arm_x_end");

  v1::UpdatePartRequest update;
  update.mutable_part()->set_name("parts/l-joint");
  update.mutable_part()->set_display_name("Elbow");
  update.mutable_update_mask()->add_paths("display_name");
  v1::Part updated;
  ASSERT_TRUE(c.parts().UpdatePart(c.NewContext().get(), update, &updated).ok());
  EXPECT_EQ(updated.revision(), 2);
  EXPECT_EQ(updated.display_name(), "Elbow");
  EXPECT_EQ(updated.grasp_points_size(), 12) << "fields outside the mask are kept";
  EXPECT_EQ(updated.mesh().info().sha256(), created.mesh().info().sha256());

  v1::ListPartsRequest list;
  v1::ListPartsResponse listed;
  ASSERT_TRUE(c.parts().ListParts(c.NewContext().get(), list, &listed).ok());
  ASSERT_EQ(listed.parts_size(), 1);
  EXPECT_TRUE(listed.parts(0).mesh().data().empty()) << "List is BASIC by default";

  v1::DeletePartRequest del;
  del.set_name("parts/l-joint");
  google::protobuf::Empty empty;
  ASSERT_TRUE(c.parts().DeletePart(c.NewContext().get(), del, &empty).ok());
  EXPECT_EQ(c.parts().GetPart(c.NewContext().get(), get, &got).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(CatalogE2E, GripperCellAndCalibrationLifecycle) {
  client::Client c = server_.NewClient();
  v1::CreateGripperRequest cg;
  cg.set_gripper_id("pg");
  *cg.mutable_gripper() = DemoGripper();
  cg.mutable_gripper()->mutable_x_tm()->add_position_m(0);
  cg.mutable_gripper()->mutable_x_tm()->add_position_m(0);
  cg.mutable_gripper()->mutable_x_tm()->add_position_m(0.01);
  for (double q : {1.0, 0.0, 0.0, 0.0}) cg.mutable_gripper()->mutable_x_tm()->add_quaternion_wxyz(q);
  v1::Gripper gripper;
  ASSERT_TRUE(c.grippers().CreateGripper(c.NewContext().get(), cg, &gripper).ok());
  EXPECT_EQ(gripper.kind(), v1::GRIPPER_KIND_PARALLEL);
  EXPECT_FALSE(gripper.has_collision_mesh());
  EXPECT_DOUBLE_EQ(gripper.x_tm().position_m(2), 0.01);

  v1::CreateCellRequest cc;
  cc.set_cell_id("cell-1");
  cc.mutable_cell()->set_default_gripper("grippers/pg");
  cc.mutable_cell()->set_robot_brand(v1::ROBOT_BRAND_UNIVERSAL_ROBOTS);
  for (double v : {0.6, 0.4, 0.3}) cc.mutable_cell()->mutable_bin()->add_inner_size_m(v);
  v1::Cell cell;
  ASSERT_TRUE(c.cells().CreateCell(c.NewContext().get(), cc, &cell).ok());
  EXPECT_EQ(cell.name(), "cells/cell-1");
  EXPECT_EQ(cell.token().rfind("bpc_", 0), 0u) << "the token comes back once";

  v1::GetCellRequest gc;
  gc.set_name("cells/cell-1");
  v1::Cell got;
  ASSERT_TRUE(c.cells().GetCell(c.NewContext().get(), gc, &got).ok());
  EXPECT_TRUE(got.token().empty()) << "the token is never readable again";

  // The cell's default gripper cannot be deleted while the cell names it.
  v1::DeleteGripperRequest dg;
  dg.set_name("grippers/pg");
  google::protobuf::Empty empty;
  EXPECT_EQ(c.grippers().DeleteGripper(c.NewContext().get(), dg, &empty).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);

  // Two active homographies: the second deactivates the first.
  for (const char* id : {"h1", "h2"}) {
    v1::CreateCalibrationRequest ck;
    ck.set_parent("cells/cell-1");
    ck.set_calibration_id(id);
    ck.mutable_calibration()->set_kind(v1::CALIBRATION_KIND_HOMOGRAPHY);
    ck.mutable_calibration()->set_active(true);
    for (double h : {0.001, 0.0, 0.1, 0.0, 0.001, -0.2, 0.0, 0.0, 1.0}) ck.mutable_calibration()->add_h_wi(h);
    v1::Calibration calibration;
    ASSERT_TRUE(c.calibrations().CreateCalibration(c.NewContext().get(), ck, &calibration).ok());
    EXPECT_TRUE(calibration.active());
  }
  v1::ListCalibrationsRequest lk;
  lk.set_parent("cells/cell-1");
  v1::ListCalibrationsResponse calibrations;
  ASSERT_TRUE(c.calibrations().ListCalibrations(c.NewContext().get(), lk, &calibrations).ok());
  ASSERT_EQ(calibrations.calibrations_size(), 2);
  EXPECT_FALSE(calibrations.calibrations(0).active()) << "h1 was deactivated";
  EXPECT_EQ(calibrations.calibrations(0).revision(), 2);
  EXPECT_TRUE(calibrations.calibrations(1).active());

  // Deleting the cell takes its calibrations and token with it; then the gripper can go.
  v1::DeleteCellRequest dc;
  dc.set_name("cells/cell-1");
  ASSERT_TRUE(c.cells().DeleteCell(c.NewContext().get(), dc, &empty).ok());
  v1::GetCalibrationRequest gk;
  gk.set_name("cells/cell-1/calibrations/h1");
  v1::Calibration gone;
  EXPECT_EQ(c.calibrations().GetCalibration(c.NewContext().get(), gk, &gone).error_code(),
            grpc::StatusCode::NOT_FOUND);
  client::Client old_cell = server_.NewClient(cell.token());
  EXPECT_EQ(old_cell.cells().GetCell(old_cell.NewContext().get(), gc, &got).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(c.grippers().DeleteGripper(c.NewContext().get(), dg, &empty).ok());
}

TEST_F(CatalogE2E, ListPaginatesWithoutGapsOrRepeats) {
  client::Client c = server_.NewClient();
  for (int i = 0; i < 7; ++i) {
    v1::CreateCellRequest cc;
    cc.set_cell_id("cell-" + std::to_string(i));
    v1::Cell cell;
    ASSERT_TRUE(c.cells().CreateCell(c.NewContext().get(), cc, &cell).ok());
  }
  std::set<std::string> seen;
  std::string token;
  int pages = 0;
  do {
    v1::ListCellsRequest req;
    req.set_page_size(3);
    req.set_page_token(token);
    v1::ListCellsResponse resp;
    ASSERT_TRUE(c.cells().ListCells(c.NewContext().get(), req, &resp).ok());
    EXPECT_LE(resp.cells_size(), 3);
    for (const auto& cell : resp.cells()) EXPECT_TRUE(seen.insert(cell.name()).second) << cell.name();
    token = resp.next_page_token();
    ++pages;
  } while (!token.empty());
  EXPECT_EQ(seen.size(), 7u);
  EXPECT_EQ(pages, 3);
}

TEST_F(CatalogE2E, UpdatesKeepHistoryAndRefuseStaleRevisions) {
  client::Client c = server_.NewClient();
  v1::CreateGripperRequest cg;
  cg.set_gripper_id("vac");
  *cg.mutable_gripper() = DemoGripper();
  cg.mutable_gripper()->set_kind(v1::GRIPPER_KIND_VACUUM);
  cg.mutable_gripper()->set_display_name("first");
  v1::Gripper g;
  ASSERT_TRUE(c.grippers().CreateGripper(c.NewContext().get(), cg, &g).ok());
  for (const char* name : {"second", "third"}) {
    v1::UpdateGripperRequest u;
    u.mutable_gripper()->set_name("grippers/vac");
    u.mutable_gripper()->set_display_name(name);
    u.mutable_gripper()->set_revision(g.revision());  // optimistic concurrency
    ASSERT_TRUE(c.grippers().UpdateGripper(c.NewContext().get(), u, &g).ok());
  }
  EXPECT_EQ(g.revision(), 3);
  v1::GetGripperRequest get;
  get.set_name("grippers/vac");
  get.set_revision(1);
  v1::Gripper old;
  ASSERT_TRUE(c.grippers().GetGripper(c.NewContext().get(), get, &old).ok());
  EXPECT_EQ(old.display_name(), "first");
  EXPECT_EQ(old.revision(), 1);
  EXPECT_FALSE(old.mesh().data().empty()) << "old revisions keep their mesh";
  get.set_revision(9);
  EXPECT_EQ(c.grippers().GetGripper(c.NewContext().get(), get, &old).error_code(), grpc::StatusCode::NOT_FOUND);

  v1::UpdateGripperRequest stale;
  stale.mutable_gripper()->set_name("grippers/vac");
  stale.mutable_gripper()->set_display_name("lost update");
  stale.mutable_gripper()->set_revision(2);
  EXPECT_EQ(c.grippers().UpdateGripper(c.NewContext().get(), stale, &g).error_code(), grpc::StatusCode::ABORTED);
}

TEST_F(CatalogE2E, CellTokenSeesOnlyItsOwnCell) {
  client::Client admin = server_.NewClient();
  std::string tokens[2];
  for (int i = 0; i < 2; ++i) {
    v1::CreateCellRequest cc;
    cc.set_cell_id("c" + std::to_string(i));
    v1::Cell cell;
    ASSERT_TRUE(admin.cells().CreateCell(admin.NewContext().get(), cc, &cell).ok());
    tokens[i] = cell.token();
  }
  client::Client c0 = server_.NewClient(tokens[0]);
  v1::ListCellsResponse cells;
  ASSERT_TRUE(c0.cells().ListCells(c0.NewContext().get(), {}, &cells).ok());
  ASSERT_EQ(cells.cells_size(), 1);
  EXPECT_EQ(cells.cells(0).name(), "cells/c0");
  // Its own calibrations: read and write.
  v1::CreateCalibrationRequest ck;
  ck.set_parent("cells/c0");
  ck.set_calibration_id("s2w");
  ck.mutable_calibration()->set_kind(v1::CALIBRATION_KIND_SENSOR_TO_WORLD);
  ck.mutable_calibration()->mutable_x_ws()->add_position_m(0.1);
  ck.mutable_calibration()->mutable_x_ws()->add_position_m(0.2);
  ck.mutable_calibration()->mutable_x_ws()->add_position_m(1.0);
  for (double q : {0.0, 1.0, 0.0, 0.0}) ck.mutable_calibration()->mutable_x_ws()->add_quaternion_wxyz(q);
  v1::Calibration calibration;
  EXPECT_TRUE(c0.calibrations().CreateCalibration(c0.NewContext().get(), ck, &calibration).ok());
  // Parts are readable with a cell token.
  v1::ListPartsResponse parts;
  EXPECT_TRUE(c0.parts().ListParts(c0.NewContext().get(), {}, &parts).ok());
}

}  // namespace
}  // namespace binpick::testing
