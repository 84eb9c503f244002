#include "engine/sim/simulated_grasp.h"

#include <gtest/gtest.h>

#include "tests/engine/recognition3d/test_parts.h"

namespace binpick {
namespace {

// A 60 x 30 x 20 mm block, its frame at the centre of its bottom face.
TriangleMesh Block() { return testing_parts::BoxAt({0.06, 0.03, 0.02}, {0, 0, 0.01}); }

Eigen::Isometry3d At(double x, double y, double z) {
  return Eigen::Isometry3d(Eigen::Translation3d(x, y, z));
}

// A TCP pose approaching straight down (+Z_T = -Z_W) at p_W, fingers closing along X_T = closing_W.
Eigen::Isometry3d TcpDown(const Eigen::Vector3d& p_W, const Eigen::Vector3d& closing_W) {
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d z = -Eigen::Vector3d::UnitZ();
  X_WT.linear().col(0) = closing_W.normalized();
  X_WT.linear().col(2) = z;
  X_WT.linear().col(1) = z.cross(closing_W.normalized());
  X_WT.translation() = p_W;
  return X_WT;
}

SimulatedGripper Cup() {
  SimulatedGripper g;
  g.kind = SimulatedGripper::Kind::kVacuum;
  return g;
}

GraspOutcome Close(const std::vector<Eigen::Isometry3d>& X_WO, const Eigen::Isometry3d& X_WT,
                   const SimulatedGripper& g, SimulatedGraspResult* out = nullptr) {
  absl::StatusOr<SimulatedGraspResult> r = SimulateGrasp(Block(), X_WO, std::vector<bool>(X_WO.size(), true), X_WT, g);
  EXPECT_TRUE(r.ok()) << r.status();
  if (!r.ok()) return GraspOutcome::kOffPart;
  if (out != nullptr) *out = *r;
  return r->outcome;
}

TEST(SimulatedGrasp, CupHoldsOnlyWhereItsLipLiesOnThePartsFace) {
  const std::vector<Eigen::Isometry3d> one = {At(0, 0, 0)};
  SimulatedGraspResult r;
  EXPECT_EQ(Close(one, TcpDown({0.0, 0.0, 0.018}, Eigen::Vector3d::UnitX()), Cup(), &r), GraspOutcome::kHeld);
  EXPECT_EQ(r.held, 0);
  // The cup's centre on the face but its lip 3 mm over the edge (x = 30 mm).
  EXPECT_EQ(Close(one, TcpDown({0.025, 0.0, 0.018}, Eigen::Vector3d::UnitX()), Cup(), &r), GraspOutcome::kNoSeal);
  // Tilted 23 deg: the lip leaves the face plane by 3 mm on either side.
  Eigen::Isometry3d tilted = TcpDown({0.0, 0.0, 0.018}, Eigen::Vector3d::UnitX());
  tilted.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()).toRotationMatrix() * tilted.linear();
  EXPECT_EQ(Close(one, tilted, Cup()), GraspOutcome::kNoSeal);
}

TEST(SimulatedGrasp, CupAcrossTwoPartsSideBySideDoesNotSeal) {
  // Two blocks flush along x (a 0.5 mm gap): the cup centred on the seam is over both.
  const std::vector<Eigen::Isometry3d> two = {At(0, 0, 0), At(0.0605, 0, 0)};
  SimulatedGraspResult r;
  EXPECT_EQ(Close(two, TcpDown({0.029, 0.0, 0.018}, Eigen::Vector3d::UnitX()), Cup(), &r), GraspOutcome::kNoSeal);
  EXPECT_EQ(r.intended, 0);
  EXPECT_EQ(r.other, 1);
}

TEST(SimulatedGrasp, FingersHoldOnlyWhenBothCloseOnThePartAlone) {
  const SimulatedGripper fingers;  // 40 mm open, fingers 50 mm long behind the TCP plane
  const std::vector<Eigen::Isometry3d> one = {At(0, 0, 0)};
  // Across the 30 mm width, TCP 10 mm into the part: held.
  EXPECT_EQ(Close(one, TcpDown({0, 0, 0.01}, Eigen::Vector3d::UnitY()), fingers), GraspOutcome::kHeld);
  // Across the 60 mm length the 40 mm fingers land in the part.
  EXPECT_EQ(Close(one, TcpDown({0, 0, 0.01}, Eigen::Vector3d::UnitX()), fingers), GraspOutcome::kFingerInPart);
  // 3 mm above the top face: the part is the intended one (within 5 mm), but the fingers close over it on nothing.
  EXPECT_EQ(Close(one, TcpDown({0, 0, 0.023}, Eigen::Vector3d::UnitY()), fingers),
            GraspOutcome::kNothingBetweenFingers);
  // Far from every part: off-part.
  EXPECT_EQ(Close(one, TcpDown({0.2, 0, 0.01}, Eigen::Vector3d::UnitY()), fingers), GraspOutcome::kOffPart);
}

TEST(SimulatedGrasp, FingersFailWhenAnotherPartLiesBetweenThem) {
  SimulatedGripper wide;
  wide.half_opening_m = 0.06;  // 120 mm open across the 60 mm length: 30 mm free on each side
  // A second block stood on its 30 x 20 mm end (20 mm along x) 5 mm beside the first, inside the opening.
  Eigen::Isometry3d X_WO1 = Eigen::Isometry3d::Identity();
  X_WO1.linear() = Eigen::AngleAxisd(0.5 * M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();  // +Z_O -> +X_W
  X_WO1.translation() = Eigen::Vector3d(0.035, 0.0, 0.030);  // x from 35 to 55 mm, z from 0 to 60 mm
  SimulatedGraspResult r;
  EXPECT_EQ(Close({At(0, 0, 0), X_WO1}, TcpDown({0, 0, 0.01}, Eigen::Vector3d::UnitX()), wide, &r),
            GraspOutcome::kOtherPartBetween);
  EXPECT_EQ(r.other, 1);
  EXPECT_EQ(Close({At(0, 0, 0)}, TcpDown({0, 0, 0.01}, Eigen::Vector3d::UnitX()), wide), GraspOutcome::kHeld);
}

TEST(SimulatedGrasp, BadGripperIsAnError) {
  SimulatedGripper g;
  g.half_opening_m = 0;
  EXPECT_EQ(SimulateGrasp(Block(), {At(0, 0, 0)}, {true}, Eigen::Isometry3d::Identity(), g).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace binpick
