#include "engine/recognition3d/pose_clustering.h"

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/test_parts.h"

namespace binpick {
namespace {

// A part whose mesh lies 0.7 m from its own origin (a scanned model kept in the scanner's coordinates, like
// opencv-doc's parasaurolophus): two hypotheses of one instance that differ by 4 degrees about the part's centre
// move that far origin by ~50 mm, more than the clustering radius. They must still form one cluster, measured at
// the part, and the cluster's pose must put the part's centre where both hypotheses put it.
TEST(ClusterPoses, MeasuresAtThePartNotAtAFarOrigin) {
  TriangleMesh mesh = testing_parts::Elbow();
  mesh.Transform(Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, -0.7)));
  auto model = PartModel::Build(mesh);
  ASSERT_TRUE(model.ok()) << model.status();
  const Eigen::Vector3d centre_O = (*model)->centre_O().cast<double>();
  EXPECT_NEAR((*model)->symmetry().point_O.z(), centre_O.z(), 1e-9);  // the anchor moved to the part

  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();
  X_SO.translation() = Eigen::Vector3d(0.05, -0.02, 1.6);  // the part centre ends up ~0.9 m in front of the sensor
  const auto turned_about_centre = [&](double angle_rad) {
    const Eigen::Vector3d c_S = X_SO * centre_O;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translate(c_S).rotate(Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitX())).translate(-c_S);
    return X * X_SO;
  };
  std::vector<PoseHypothesis> hypotheses(2);
  hypotheses[0].X_SO = turned_about_centre(+0.035);
  hypotheses[0].votes = 30;
  hypotheses[0].reference = 1;
  hypotheses[1].X_SO = turned_about_centre(-0.035);
  hypotheses[1].votes = 30;
  hypotheses[1].reference = 2;
  ASSERT_GT((hypotheses[0].X_SO.translation() - hypotheses[1].X_SO.translation()).norm(),
            ClusteringParams{}.max_translation_rel * (*model)->diameter_m());

  const std::vector<PoseCluster> clusters = ClusterPoses(hypotheses, **model);
  ASSERT_EQ(clusters.size(), 1u);
  EXPECT_EQ(clusters[0].distinct_references, 2);
  EXPECT_LT((clusters[0].X_SO * centre_O - X_SO * centre_O).norm(), 1e-6);
  EXPECT_LT(SymmetricPoseDistance(clusters[0].X_SO, X_SO, (*model)->symmetry()).rotation_rad, 1e-6);
}

// Hypotheses of two instances a diameter apart form two clusters, the one with more votes first; a hypothesis
// within the radius of the first joins it and moves its vote-weighted mean; each cluster counts its references.
TEST(ClusterPoses, SeparatesInstancesAndSortsClustersByVotes) {
  auto model = PartModel::Build(testing_parts::Elbow());
  ASSERT_TRUE(model.ok()) << model.status();
  const double D = (*model)->diameter_m();
  const Eigen::Vector3d anchor_O = (*model)->symmetry().point_O;
  const auto at = [&](const Eigen::Vector3d& p_S, float votes, int32_t reference) {
    PoseHypothesis h;
    h.X_SO = Eigen::Translation3d(p_S - anchor_O);  // anchor point at p_S
    h.votes = votes;
    h.reference = reference;
    return h;
  };
  const Eigen::Vector3d a_S(0.0, 0.0, 0.9), b_S(D, 0.0, 0.9);
  const std::vector<PoseHypothesis> hypotheses = {at(a_S, 10, 1), at(b_S, 30, 2),
                                                  at(a_S + Eigen::Vector3d(0.02 * D, 0, 0), 30, 3), at(b_S, 5, 2)};
  const std::vector<PoseCluster> clusters = ClusterPoses(hypotheses, **model);
  ASSERT_EQ(clusters.size(), 2u);
  EXPECT_EQ(clusters[0].votes, 40.0);  // a: 10 + 30, though b was clustered first
  EXPECT_EQ(clusters[0].members, 2);
  EXPECT_EQ(clusters[0].distinct_references, 2);
  EXPECT_NEAR((clusters[0].X_SO * anchor_O - (a_S + Eigen::Vector3d(0.015 * D, 0, 0))).norm(), 0.0, 1e-9);
  EXPECT_EQ(clusters[1].votes, 35.0);
  EXPECT_EQ(clusters[1].members, 2);
  EXPECT_EQ(clusters[1].distinct_references, 1);  // both from reference 2
  EXPECT_NEAR((clusters[1].X_SO * anchor_O - b_S).norm(), 0.0, 1e-9);
}

}  // namespace
}  // namespace binpick
