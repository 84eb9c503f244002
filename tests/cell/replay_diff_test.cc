// binpick replay's comparison (clients/cpp/replay_diff.h) on hand-made replies: what counts as the same, a moved
// pose, an added or removed grasp, a status change, and what is only a note.

#include "clients/cpp/replay_diff.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

namespace binpick::client {
namespace {

namespace v1 = binpick::v1;

v1::Pose PoseAt(double x_m, double y_m, double z_m, double yaw_deg = 0) {
  v1::Pose pose;
  for (double v : {x_m, y_m, z_m}) pose.add_position_m(v);
  const double half = 0.5 * yaw_deg * M_PI / 180.0;
  for (double v : {std::cos(half), 0.0, 0.0, std::sin(half)}) pose.add_quaternion_wxyz(v);
  return pose;
}

v1::PlanPicksResponse Reply() {
  v1::PlanPicksResponse reply;
  reply.set_status(v1::PICK_STATUS_GRASPS_FOUND);
  reply.set_frame("W");
  for (int i = 0; i < 2; ++i) {
    v1::Detection* d = reply.add_detections();
    d->set_id(i);
    *d->mutable_x_wo() = PoseAt(0.1 * i, 0, 0.05);
    v1::Grasp* g = reply.add_grasps();
    g->set_rank(i + 1);
    g->set_detection_id(i);
    g->set_grasp_point(i == 0 ? "arm_end" : "corner");
    *g->mutable_x_wt() = PoseAt(0.1 * i, 0.01, 0.06);
  }
  return reply;
}

v1::RecordedPlanPicks Recorded(const v1::PlanPicksResponse& reply) {
  v1::RecordedPlanPicks r;
  r.mutable_request()->set_cell("cells/bin");
  *r.mutable_response() = reply;
  return r;
}

TEST(ReplayDiff, TheSameAnswerWithinTheTolerancesIsNoChange) {
  v1::PlanPicksResponse now = Reply();
  *now.mutable_grasps(0)->mutable_x_wt() = PoseAt(0.0005, 0.01, 0.06, 0.5);  // 0.5 mm, 0.5 deg
  std::reverse(now.mutable_detections()->begin(), now.mutable_detections()->end());  // order is not identity
  const ReplayDiff d = CompareReplay(Recorded(Reply()), 0, "", now, {});
  EXPECT_TRUE(d.changes.empty()) << d.changes[0];
}

TEST(ReplayDiff, AGraspBeyondTheToleranceIsMovedAndOneOfAnotherGraspPointIsRemovedAndAdded) {
  v1::PlanPicksResponse now = Reply();
  *now.mutable_grasps(0)->mutable_x_wt() = PoseAt(0.005, 0.01, 0.06);  // 5 mm
  now.mutable_grasps(1)->set_grasp_point("edge");                      // same place, another grasp point
  const ReplayDiff d = CompareReplay(Recorded(Reply()), 0, "", now, {});
  EXPECT_EQ(d.grasps_moved, 1);
  EXPECT_EQ(d.grasps_removed, 1);
  EXPECT_EQ(d.grasps_added, 1);
  ASSERT_EQ(d.changes.size(), 3u);
  EXPECT_NE(d.changes[0].find("grasp rank 1 arm_end moved 5.00 mm, 0.00 deg"), std::string::npos) << d.changes[0];
  // Rotation alone: 3 deg about z is beyond 1 deg; with --rotation-tolerance-deg 5 it is not.
  v1::PlanPicksResponse turned = Reply();
  *turned.mutable_grasps(0)->mutable_x_wt() = PoseAt(0.0, 0.01, 0.06, 3.0);
  EXPECT_EQ(CompareReplay(Recorded(Reply()), 0, "", turned, {}).grasps_moved, 1);
  ReplayTolerance loose;
  loose.rotation_deg = 5;
  EXPECT_TRUE(CompareReplay(Recorded(Reply()), 0, "", turned, loose).changes.empty());
}

TEST(ReplayDiff, StatusChangesRanksAndMissingDetectionsAreChangesRevisionsAreNotes) {
  v1::PlanPicksResponse now = Reply();
  now.mutable_detections()->RemoveLast();
  now.mutable_grasps()->RemoveLast();
  now.set_status(v1::PICK_STATUS_NOT_PICKABLE);
  now.set_part_revision(2);
  ReplayDiff d = CompareReplay(Recorded(Reply()), 0, "", now, {});
  EXPECT_TRUE(d.status_changed);
  EXPECT_EQ(d.detections_removed, 1);
  EXPECT_EQ(d.grasps_removed, 1);
  ASSERT_EQ(d.notes.size(), 1u);
  EXPECT_NE(d.notes[0].find("revision 0 then"), std::string::npos) << d.notes[0];
  // A grasp that is now second.
  v1::PlanPicksResponse reranked = Reply();
  reranked.mutable_grasps(0)->set_rank(2);
  reranked.mutable_grasps(1)->set_rank(1);
  EXPECT_EQ(CompareReplay(Recorded(Reply()), 0, "", reranked, {}).grasps_reranked, 2);
  // The gRPC status: OK then, NOT_FOUND now.
  d = CompareReplay(Recorded(Reply()), 5, "parts/l-joint not found", v1::PlanPicksResponse(), {});
  EXPECT_TRUE(d.status_changed);
  ASSERT_EQ(d.changes.size(), 1u);
  EXPECT_EQ(d.changes[0], "gRPC status OK -> NOT_FOUND: parts/l-joint not found");
  // The same error then and now is the same answer.
  v1::RecordedPlanPicks failed = Recorded(v1::PlanPicksResponse());
  failed.set_status_code(5);
  EXPECT_TRUE(CompareReplay(failed, 5, "x", v1::PlanPicksResponse(), {}).changes.empty());
}

}  // namespace
}  // namespace binpick::client
