#pragma once
// The replicas' catalog check (issue #18), shared by ReplicasE2E (SQLite) and PostgresE2E (PostgreSQL): a gripper's
// TCP offset and a new active homography (another belt height) written through replica a are used by the very next
// PlanPicks on replica b (nothing cached by name or revision there). Both serve one database holding the plant
// catalog and cell c1 (CreatePlantCatalog, CreatePlantCell).

#include <cmath>

#include <gtest/gtest.h>

#include "binpick/v1/grippers.grpc.pb.h"
#include "server/proto_convert.h"
#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/plant_fixture.h"

namespace binpick::testing {

inline binpick::v1::PlanPicksResponse ReplicaPick(client::Client& c, const binpick::v1::PlanPicksRequest& request,
                                                  grpc::Status* status) {
  binpick::v1::PlanPicksResponse reply;
  *status = c.picks().PlanPicks(c.NewContext().get(), request, &reply);
  return reply;
}

// gtest assertions inside; call it through ASSERT_NO_FATAL_FAILURE.
inline void ExpectCatalogChangesThroughAAreUsedByB(const BinpickdProcess& a, const BinpickdProcess& b,
                                                   const PlantInputs& inputs) {
  namespace v1 = binpick::v1;
  client::Client on_a = a.NewClient(), on_b = b.NewClient();
  const v1::PlanPicksRequest request = PlantPickRequest(inputs, "cells/c1", false);
  grpc::Status status;
  const v1::PlanPicksResponse before = ReplicaPick(on_b, request, &status);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_GT(before.grasps_size(), 0);
  EXPECT_EQ(before.gripper_revision(), 1);

  v1::UpdateGripperRequest ug;
  ug.mutable_gripper()->set_name("grippers/pg");
  *ug.mutable_gripper()->mutable_x_gt() = server::PoseToProto(Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.03)));
  ug.mutable_update_mask()->add_paths("x_gt");
  v1::Gripper updated;
  ASSERT_TRUE(on_a.grippers().UpdateGripper(on_a.NewContext().get(), ug, &updated).ok());
  const v1::PlanPicksResponse after_gripper = ReplicaPick(on_b, request, &status);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(after_gripper.gripper_revision(), updated.revision());
  ASSERT_GT(after_gripper.grasps_size(), 0);
  const auto z = [](const v1::PlanPicksResponse& r) { return r.grasps(0).x_wt().position_m(2); };
  EXPECT_GT(std::abs(z(after_gripper) - z(before)), 0.005) << "replica b still uses the old X_GT";

  v1::SolveHomographyRequest sh;
  sh.set_parent("cells/c1");
  sh.set_calibration_id("raised");
  sh.set_plane_z_m(0.05);
  // Held in a variable: a range-for over *ReadPixelPairsCsv(...) iterates a destroyed temporary (it crashed 1 run in 3).
  const auto pairs = client::ReadPixelPairsCsv(DemoFile("seed_table3_pairs.csv"));
  ASSERT_TRUE(pairs.ok()) << pairs.status();
  for (const auto& p : *pairs) *sh.add_pairs() = p;
  v1::Calibration raised;
  ASSERT_TRUE(on_a.calibrations().SolveHomography(on_a.NewContext().get(), sh, &raised).ok());
  const v1::PlanPicksResponse after_calibration = ReplicaPick(on_b, request, &status);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(after_calibration.calibration(), "cells/c1/calibrations/raised");
  ASSERT_GT(after_calibration.grasps_size(), 0);
  EXPECT_NEAR(z(after_calibration) - z(after_gripper), 0.05, 1e-6) << "replica b still uses the old homography";
}

}  // namespace binpick::testing
