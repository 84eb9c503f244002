// Which grasp of a reply the cell takes next: the best one first, then only grasps on detections not picked yet
// that the reply declares independent of every detection already picked from the scan.

#include "clients/cell/grasp_choice.h"

#include <gtest/gtest.h>

namespace binpick::cell {
namespace {

namespace v1 = binpick::v1;

// A reply whose grasps are given in rank order as {detection, independent_of_detections}.
v1::PlanPicksResponse Reply(const std::vector<std::pair<int, std::vector<int>>>& grasps) {
  v1::PlanPicksResponse reply;
  for (const auto& [detection, independent_of] : grasps) {
    v1::Grasp* g = reply.add_grasps();
    g->set_detection_id(detection);
    g->set_rank(reply.grasps_size());
    for (int d : independent_of) g->add_independent_of_detections(d);
  }
  return reply;
}

TEST(GraspChoice, TakesTheBestRankedGraspWhenNothingIsPickedYet) {
  const v1::PlanPicksResponse reply = Reply({{3, {}}, {1, {3}}});
  const v1::Grasp* grasp = NextIndependentGrasp(reply, {});
  ASSERT_NE(grasp, nullptr);
  EXPECT_EQ(grasp->detection_id(), 3);
}

TEST(GraspChoice, SkipsGraspsOnPickedDetectionsAndOnesNotIndependentOfThem) {
  // Detection 0 picked: its second grasp is out, detection 1 depends on it, detection 2 is independent.
  const v1::PlanPicksResponse reply = Reply({{0, {1, 2}}, {0, {1, 2}}, {1, {2}}, {2, {0, 1}}});
  const v1::Grasp* grasp = NextIndependentGrasp(reply, {0});
  ASSERT_NE(grasp, nullptr);
  EXPECT_EQ(grasp->detection_id(), 2);
  EXPECT_EQ(grasp->rank(), 4);
}

TEST(GraspChoice, NeedsIndependenceOfEveryPickedDetection) {
  const v1::PlanPicksResponse reply = Reply({{0, {}}, {1, {}}, {2, {0}}, {3, {0, 1}}});
  const v1::Grasp* grasp = NextIndependentGrasp(reply, {0, 1});
  ASSERT_NE(grasp, nullptr);
  EXPECT_EQ(grasp->detection_id(), 3);
  EXPECT_EQ(NextIndependentGrasp(reply, {0, 1, 3}), nullptr);
}

TEST(GraspChoice, NoGraspInAnEmptyReply) { EXPECT_EQ(NextIndependentGrasp(v1::PlanPicksResponse(), {}), nullptr); }

}  // namespace
}  // namespace binpick::cell
