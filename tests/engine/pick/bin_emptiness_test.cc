// Bin emptiness (engine/pick/bin_emptiness.h): unexplained surface in a known bin means it is not empty.
#include "engine/pick/bin_emptiness.h"

#include <gtest/gtest.h>

namespace binpick {
namespace {

std::shared_ptr<const PartModel> BoxModel() {
  absl::StatusOr<std::shared_ptr<const PartModel>> model = PartModel::Build(MakeBoxMesh(Eigen::Vector3d(0.06, 0.04, 0.02)), {});
  EXPECT_TRUE(model.ok()) << model.status();
  return *model;
}

TEST(BinEmptiness, UnrecognizedSurfaceNeedsAKnownBinAndATenthOfTheModelsPoints) {
  const std::shared_ptr<const PartModel> model = BoxModel();
  const int64_t min_points = MinUnrecognizedPoints(*model);
  EXPECT_EQ(min_points, std::max<int64_t>(1, static_cast<int64_t>(model->points_O().size() / 10)));
  EXPECT_FALSE(UnrecognizedSurface(min_points - 1, true, *model, "parts/box").has_value());
  EXPECT_FALSE(UnrecognizedSurface(10 * min_points, false, *model, "parts/box").has_value());
  const std::optional<PickRejection> surface = UnrecognizedSurface(min_points, true, *model, "parts/box");
  ASSERT_TRUE(surface.has_value());
  EXPECT_EQ(surface->reason, PickRejectionReason::kUnrecognizedSurface);
  EXPECT_EQ(surface->detection_id, -1);
  EXPECT_NE(surface->message.find("no parts/box recognized: the bin is not empty"), std::string::npos);
}

}  // namespace
}  // namespace binpick
