#include "engine/recognition3d/best_first_search.h"

#include <chrono>

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/stage_scene.h"

namespace binpick {
namespace {

StageClock::time_point InOneMinute() { return StageClock::now() + std::chrono::minutes(1); }

TEST(BestFirstSearch, FindsUpToMaxInstancesAtTrueInstancesBestScoreFirst) {
  testing_parts::StageScene scene = testing_parts::MakeStageScene(6, 11);
  scene.params.max_instances = 3;
  BestFirstSearch search(*scene.model, scene.scene_S, *scene.range, scene.params);
  EXPECT_GT(search.references_available(), 100);
  DetectionResult result;
  search.Run(StageClock::now(), InOneMinute(), &result);
  ASSERT_EQ(result.detections.size(), 3u);
  EXPECT_FALSE(result.budget_exhausted);
  for (size_t k = 0; k < result.detections.size(); ++k) {
    double best = 1e9;
    for (const auto& inst : scene.bin.instances) {
      best = std::min(best, testing_parts::AddS(*scene.model, result.detections[k].X_SO, inst.X_SO));
    }
    EXPECT_LT(best, 0.1 * scene.model->diameter_m()) << "detection " << k;
    if (k > 0) EXPECT_GE(result.detections[k - 1].score, result.detections[k].score);
  }
  EXPECT_GE(result.first_detection_s, 0.0);
  EXPECT_GT(result.references_voted, 0);
  EXPECT_GE(result.clusters_tested, 3);
  EXPECT_GT(result.unexplained_points, 0);
  EXPECT_LT(result.unexplained_points, static_cast<int64_t>(scene.scene_S.size()));
}

TEST(BestFirstSearch, PassedDeadlineEndsTheSearchBeforeItsFirstRound) {
  const testing_parts::StageScene scene = testing_parts::MakeStageScene(3, 11);
  BestFirstSearch search(*scene.model, scene.scene_S, *scene.range, scene.params);
  DetectionResult result;
  search.Run(StageClock::now(), StageClock::now(), &result);
  EXPECT_TRUE(result.budget_exhausted);
  EXPECT_TRUE(result.detections.empty());
  EXPECT_EQ(result.references_voted, 0);
  EXPECT_EQ(result.unexplained_points, static_cast<int64_t>(scene.scene_S.size()));
}

TEST(BestFirstSearch, EndsWhenTheReferencesAreExhaustedAndNothingIsLeftToTry) {
  testing_parts::StageScene scene = testing_parts::MakeStageScene(3, 11);
  scene.params.max_instances = 50;
  scene.params.max_references = 24;
  BestFirstSearch search(*scene.model, scene.scene_S, *scene.range, scene.params);
  DetectionResult result;
  search.Run(StageClock::now(), InOneMinute(), &result);
  EXPECT_FALSE(result.budget_exhausted);
  EXPECT_LE(result.references_voted, 24);
  EXPECT_LT(static_cast<int>(result.detections.size()), 50);
}

}  // namespace
}  // namespace binpick
