#include "server/pick_recorder.h"

#include <gtest/gtest.h>

namespace binpick::server {
namespace {

namespace v1 = binpick::v1;

RecordedPick PickWithGrasp(const std::string& cell, const std::string& grasp_point, double x_m) {
  RecordedPick pick;
  pick.cell = cell;
  pick.time_us = 1000;
  pick.reply.set_status(v1::PICK_STATUS_GRASPS_FOUND);
  v1::Grasp* g = pick.reply.add_grasps();
  g->set_rank(1);
  g->set_grasp_point(grasp_point);
  for (double v : {x_m, 0.2, 0.05}) g->mutable_x_wt()->add_position_m(v);
  pick.reply.set_debug_png("png-bytes");
  pick.debug_png = "png-bytes";
  return pick;
}

TEST(PickRecorder, KeepsTheLastNPerRecordedCellNewestFirst) {
  PickRecorder recorder(2, {});
  for (int i = 0; i < 5; ++i) recorder.Record(PickWithGrasp("cells/a", "g" + std::to_string(i), 0.1));
  const std::vector<RecordedPick> picks = recorder.Picks("cells/a");
  ASSERT_EQ(picks.size(), 2u);
  EXPECT_EQ(picks[0].reply.grasps(0).grasp_point(), "g4");
  EXPECT_EQ(picks[1].reply.grasps(0).grasp_point(), "g3");
  EXPECT_GT(picks[0].id, picks[1].id);
  EXPECT_TRUE(picks[0].debug_png.empty()) << "copies without pictures unless asked";
  EXPECT_EQ(picks[0].debug_png_bytes, 9u);
  EXPECT_TRUE(picks[0].reply.debug_png().empty()) << "the picture is kept once, not in the reply too";
  EXPECT_EQ(*recorder.DebugPng("cells/a", picks[0].id), "png-bytes");
  EXPECT_FALSE(recorder.DebugPng("cells/a", 1).has_value()) << "the ring moved on";
  EXPECT_EQ(recorder.Activity("cells/a").plan_picks, 5);
}

TEST(PickRecorder, RecordsOnlyNamedCellsButNotesEveryCellsActivity) {
  PickRecorder recorder(3, {"cells/a"});
  recorder.Record(PickWithGrasp("cells/b", "g", 0.1));
  EXPECT_TRUE(recorder.Picks("cells/b").empty());
  EXPECT_EQ(recorder.Activity("cells/b").last_status, "PICK_STATUS_GRASPS_FOUND");
  EXPECT_FALSE(PickRecorder(0, {}).Records("cells/a"));
  EXPECT_TRUE(recorder.Records("cells/a"));
  EXPECT_FALSE(recorder.Records("cells/b"));
}

TEST(PickRecorder, JoinsAnOutcomeToTheNewestPickWithThatGraspAndPosition) {
  PickRecorder recorder(5, {});
  recorder.Record(PickWithGrasp("cells/a", "arm", 0.100));
  recorder.Record(PickWithGrasp("cells/a", "arm", 0.300));
  recorder.Record(PickWithGrasp("cells/a", "end", 0.100));
  EXPECT_FALSE(recorder.JoinOutcome("cells/a", {0.2, 0.2, 0.05}, {"arm", 0, true, "", 5}))
      << "no grasp within 2 mm";
  EXPECT_TRUE(recorder.JoinOutcome("cells/a", {0.1005, 0.2, 0.05}, {"arm", 0, false, "dropped", 6}));
  const std::vector<RecordedPick> picks = recorder.Picks("cells/a");
  EXPECT_FALSE(picks[0].outcome.has_value()) << "other grasp point";
  EXPECT_FALSE(picks[1].outcome.has_value()) << "other position";
  ASSERT_TRUE(picks[2].outcome.has_value());
  EXPECT_EQ(picks[2].outcome->reason, "dropped");
  EXPECT_EQ(picks[2].outcome->grasp_rank, 1);
}

}  // namespace
}  // namespace binpick::server
