#include "engine/sim/pose_metrics.h"

#include <cmath>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "engine/recognition3d/part_model.h"
#include "tests/engine/recognition3d/test_parts.h"

namespace binpick {
namespace {

// The half turns about the principal axes of mesh_O through its area centroid (X_OO').
std::vector<Eigen::Isometry3d> PrincipalHalfTurns(const TriangleMesh& mesh_O) {
  const std::vector<Eigen::Vector3d> s = SampleMeshSurface(mesh_O, 20000);
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : s) c += p;
  c /= s.size();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : s) cov += (p - c) * (p - c).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> pca(cov);
  std::vector<Eigen::Isometry3d> turns;
  for (int k = 0; k < 3; ++k) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(M_PI, pca.eigenvectors().col(k)).toRotationMatrix();
    X.translation() = c - X.linear() * c;
    turns.push_back(X);
  }
  return turns;
}

Eigen::Isometry3d SomePose() {
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  X_WO.translation() = Eigen::Vector3d(0.1, -0.05, 0.3);
  return X_WO;
}

TEST(SymmetricPoseMetric, RejectsTheElbowTurnedEndForEndThatAddSAccepts) {
  const TriangleMesh elbow = testing_parts::Elbow();
  absl::StatusOr<std::shared_ptr<const PartModel>> model = PartModel::Build(elbow);
  ASSERT_TRUE(model.ok()) << model.status();
  absl::StatusOr<PartSymmetries> symmetries = FindPartSymmetries(elbow);
  ASSERT_TRUE(symmetries.ok());
  const SymmetricPoseMetric metric(elbow, *symmetries);
  const double d = (*model)->diameter_m();
  const Eigen::Isometry3d X_WO = SomePose();
  int adds_accepted = 0;
  for (const Eigen::Isometry3d& X_OO : PrincipalHalfTurns(elbow)) {
    const Eigen::Isometry3d X_WO_turned = X_WO * X_OO;
    const double adds = testing_parts::AddS(**model, X_WO_turned, X_WO);
    adds_accepted += adds < 0.1 * d;
    EXPECT_GT(metric.Add(X_WO_turned, X_WO), 0.1 * d) << "ADD-S " << adds / d << " D";
    EXPECT_NEAR(metric.Error(X_WO_turned, X_WO).rotation_rad, M_PI, 1e-6);
  }
  EXPECT_GE(adds_accepted, 1);  // the softer yardstick counted at least one of these turns as correct
  EXPECT_LT(metric.Add(X_WO, X_WO), 1e-9);
}

TEST(SymmetricPoseMetric, AcceptsTrueSymmetriesOfTheShaftAndTheBox) {
  const TriangleMesh shaft = testing_parts::Shaft();
  absl::StatusOr<PartSymmetries> round = FindPartSymmetries(shaft);
  ASSERT_TRUE(round.ok());
  const SymmetricPoseMetric shaft_metric(shaft, *round);
  const Eigen::Isometry3d X_WO = SomePose();
  Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
  turn.linear() = Eigen::AngleAxisd(0.65, Eigen::Vector3d::UnitZ()).toRotationMatrix();  // 37 deg about its axis
  EXPECT_LT(shaft_metric.Add(X_WO * turn, X_WO), 5e-5);
  EXPECT_LT(shaft_metric.Error(X_WO * turn, X_WO).rotation_rad, 0.5 * M_PI / 180.0);
  turn.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();  // end for end: wrong
  EXPECT_GT(shaft_metric.Add(X_WO * turn, X_WO), 0.1 * 0.07);

  const TriangleMesh box = testing_parts::BoxAt({0.06, 0.04, 0.02}, {0, 0, 0});
  absl::StatusOr<PartSymmetries> box_symmetries = FindPartSymmetries(box);
  ASSERT_TRUE(box_symmetries.ok());
  const SymmetricPoseMetric box_metric(box, *box_symmetries);
  for (const Eigen::Vector3d axis : {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()}) {
    const Eigen::Isometry3d half(Eigen::AngleAxisd(M_PI, axis));
    EXPECT_LT(box_metric.Add(X_WO * half, X_WO), 5e-5);  // the axes fitted to surface samples: within 0.05 mm
    EXPECT_LT(box_metric.Error(X_WO * half, X_WO).rotation_rad, 0.1 * M_PI / 180.0);
  }
  turn.linear() = Eigen::AngleAxisd(0.5 * M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();  // a quarter: wrong
  EXPECT_GT(box_metric.Add(X_WO * turn, X_WO), 0.005);
}

TEST(SymmetricPoseMetric, TellsAFlatElbowFromOneOnEdge) {
  const TriangleMesh elbow = testing_parts::Elbow();  // 25 mm thick along Z_O
  const SymmetricPoseMetric metric(elbow, *FindPartSymmetries(elbow));
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.linear() = Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_TRUE(metric.LiesFlat(X_WO));
  X_WO.linear() = Eigen::AngleAxisd(0.5 * M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_FALSE(metric.LiesFlat(X_WO));
}

TEST(MatchOneToOne, ADuplicateOfAMatchedInstanceIsAFalsePositive) {
  // Two detections on instance 0 (the second a little worse), one on instance 1, one on nothing.
  const std::vector<std::vector<double>> add = {{0.001, 0.2}, {0.002, 0.2}, {0.3, 0.004}, {0.5, 0.5}};
  const OneToOneMatch m = MatchOneToOne(add, 2, 0.01);
  EXPECT_EQ(m.instance_of_detection, (std::vector<int>{0, -1, 1, -1}));
  EXPECT_EQ(m.detection_of_instance, (std::vector<int>{0, 2}));
}

}  // namespace
}  // namespace binpick
