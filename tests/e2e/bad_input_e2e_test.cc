// Bad input over real gRPC: each case asserts the exact status code and that the database is unchanged.

#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;

void SetPose(v1::Pose* pose, const std::vector<double>& p, const std::vector<double>& q) {
  pose->Clear();
  for (double v : p) pose->add_position_m(v);
  for (double v : q) pose->add_quaternion_wxyz(v);
}

struct BadCase {
  const char* name;
  grpc::StatusCode expected;
  std::function<grpc::Status(client::Client& admin, client::Client& cell0)> call;
};

class BadInputE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(server_.ok()) << server_.log();
    client::Client admin = server_.NewClient();
    v1::CreatePartRequest cp;
    cp.set_part_id("existing");
    *cp.mutable_part() = DemoPart();
    v1::Part part;
    ASSERT_TRUE(admin.parts().CreatePart(admin.NewContext().get(), cp, &part).ok());
    for (int i = 0; i < 2; ++i) {
      v1::CreateCellRequest cc;
      cc.set_cell_id("c" + std::to_string(i));
      v1::Cell cell;
      ASSERT_TRUE(admin.cells().CreateCell(admin.NewContext().get(), cc, &cell).ok());
      cell_tokens_[i] = cell.token();
    }
  }
  TempDir dir_;
  // Small limits so that "huge" and "oversize" cases stay cheap: 1 MiB meshes, 4 MiB messages.
  BinpickdProcess server_{dir_.file("binpick.db"), {"--max-mesh-mib", "1", "--max-message-mib", "4"}};
  std::string cell_tokens_[2];
};

v1::CreatePartRequest PartRequest(const std::string& id) {
  v1::CreatePartRequest req;
  req.set_part_id(id);
  *req.mutable_part() = DemoPart();
  return req;
}

grpc::Status CreatePart(client::Client& c, const v1::CreatePartRequest& req) {
  v1::Part out;
  return c.parts().CreatePart(c.NewContext().get(), req, &out);
}

TEST_F(BadInputE2E, EveryBadRequestGetsItsExactCodeAndChangesNothing) {
  const std::vector<BadCase> cases = {
      {"unknown part", grpc::StatusCode::NOT_FOUND,
       [](client::Client& a, client::Client&) {
         v1::GetPartRequest req;
         req.set_name("parts/nope");
         v1::Part out;
         return a.parts().GetPart(a.NewContext().get(), req, &out);
       }},
      {"unknown calibration parent", grpc::StatusCode::NOT_FOUND,
       [](client::Client& a, client::Client&) {
         v1::ListCalibrationsRequest req;
         req.set_parent("cells/nope");
         v1::ListCalibrationsResponse out;
         return a.calibrations().ListCalibrations(a.NewContext().get(), req, &out);
       }},
      {"delete unknown cell", grpc::StatusCode::NOT_FOUND,
       [](client::Client& a, client::Client&) {
         v1::DeleteCellRequest req;
         req.set_name("cells/nope");
         google::protobuf::Empty out;
         return a.cells().DeleteCell(a.NewContext().get(), req, &out);
       }},
      {"cell names an unknown default part", grpc::StatusCode::NOT_FOUND,
       [](client::Client& a, client::Client&) {
         v1::CreateCellRequest req;
         req.set_cell_id("c9");
         req.mutable_cell()->set_default_part("parts/nope");
         v1::Cell out;
         return a.cells().CreateCell(a.NewContext().get(), req, &out);
       }},
      {"duplicate id", grpc::StatusCode::ALREADY_EXISTS,
       [](client::Client& a, client::Client&) { return CreatePart(a, PartRequest("existing")); }},
      {"malformed id", grpc::StatusCode::INVALID_ARGUMENT,
       [](client::Client& a, client::Client&) { return CreatePart(a, PartRequest("Bad/Id")); }},
      {"malformed name", grpc::StatusCode::INVALID_ARGUMENT,
       [](client::Client& a, client::Client&) {
         v1::GetPartRequest req;
         req.set_name("grippers/existing");
         v1::Part out;
         return a.parts().GetPart(a.NewContext().get(), req, &out);
       }},
      {"empty mesh", grpc::StatusCode::INVALID_ARGUMENT,
       [](client::Client& a, client::Client&) {
         auto req = PartRequest("p1");
         req.mutable_part()->mutable_mesh()->clear_data();
         return CreatePart(a, req);
       }},
      {"broken mesh", grpc::StatusCode::INVALID_ARGUMENT,
       [](client::Client& a, client::Client&) {
         auto req = PartRequest("p1");
         req.mutable_part()->mutable_mesh()->set_format(v1::MESH_FORMAT_STL);
         req.mutable_part()->mutable_mesh()->set_data("solid broken\n facet normal 0 0 1\n outer loop\n vertex 0 0");
         return CreatePart(a, req);
       }},
      {"mesh without unit", grpc::StatusCode::INVALID_ARGUMENT,
       [](client::Client& a, client::Client&) {
         auto req = PartRequest("p1");
         req.mutable_part()->mutable_mesh()->clear_unit();
         return CreatePart(a, req);
       }},
      {"huge mesh", grpc::StatusCode::RESOURCE_EXHAUSTED,
       [](client::Client& a, client::Client&) {
         auto req = PartRequest("p1");
         std::string big = req.part().mesh().data();
         while (big.size() < (2u << 20)) big += req.part().mesh().data();  // 2 MiB > 1 MiB limit
         req.mutable_part()->mutable_mesh()->set_data(big);
         return CreatePart(a, req);
       }},
      {"oversize message", grpc::StatusCode::RESOURCE_EXHAUSTED,
       [](client::Client& a, client::Client&) {
         auto req = PartRequest("p1");
         req.mutable_part()->set_display_name(std::string(5u << 20, 'x'));  // 5 MiB > 4 MiB
         return CreatePart(a, req);
       }},
      {"NaN in a grasp pose", grpc::StatusCode::INVALID_ARGUMENT,
       [](client::Client& a, client::Client&) {
         auto req = PartRequest("p1");
         SetPose(req.mutable_part()->mutable_grasp_points(0)->mutable_x_og(), {0, NAN, 0}, {1, 0, 0, 0});
         return CreatePart(a, req);
       }},
      {"non-orthonormal rotation (quaternion norm 2)", grpc::StatusCode::INVALID_ARGUMENT,
       [](client::Client& a, client::Client&) {
         auto req = PartRequest("p1");
         SetPose(req.mutable_part()->mutable_grasp_points(0)->mutable_x_og(), {0, 0, 0}, {1, 1, 1, 1});
         return CreatePart(a, req);
       }},
      {"pose with 2 position values", grpc::StatusCode::INVALID_ARGUMENT,
       [](client::Client& a, client::Client&) {
         v1::CreateCellRequest req;
         req.set_cell_id("c9");
         SetPose(req.mutable_cell()->mutable_x_ws(), {0, 0}, {1, 0, 0, 0});
         v1::Cell out;
         return a.cells().CreateCell(a.NewContext().get(), req, &out);
       }},
      {"duplicate grasp point names", grpc::StatusCode::INVALID_ARGUMENT,
       [](client::Client& a, client::Client&) {
         auto req = PartRequest("p1");
         req.mutable_part()->mutable_grasp_points(1)->set_name("arm_x_end");
         return CreatePart(a, req);
       }},
      {"discrete symmetry of order 1", grpc::StatusCode::INVALID_ARGUMENT,
       [](client::Client& a, client::Client&) {
         auto req = PartRequest("p1");
         req.mutable_part()->mutable_grasp_points(0)->mutable_symmetry()->set_order(1);
         return CreatePart(a, req);
       }},
      {"singular homography", grpc::StatusCode::INVALID_ARGUMENT,
       [](client::Client& a, client::Client&) {
         v1::CreateCalibrationRequest req;
         req.set_parent("cells/c0");
         req.set_calibration_id("h");
         req.mutable_calibration()->set_kind(v1::CALIBRATION_KIND_HOMOGRAPHY);
         for (int i = 0; i < 9; ++i) req.mutable_calibration()->add_h_wi(1.0);
         v1::Calibration out;
         return a.calibrations().CreateCalibration(a.NewContext().get(), req, &out);
       }},
      {"update mask names a server field", grpc::StatusCode::INVALID_ARGUMENT,
       [](client::Client& a, client::Client&) {
         v1::UpdatePartRequest req;
         req.mutable_part()->set_name("parts/existing");
         req.mutable_update_mask()->add_paths("revision");
         v1::Part out;
         return a.parts().UpdatePart(a.NewContext().get(), req, &out);
       }},
      {"bad page token", grpc::StatusCode::INVALID_ARGUMENT,
       [](client::Client& a, client::Client&) {
         v1::ListPartsRequest req;
         req.set_page_token("bm90IGEgdG9rZW4");
         v1::ListPartsResponse out;
         return a.parts().ListParts(a.NewContext().get(), req, &out);
       }},
      {"missing token", grpc::StatusCode::UNAUTHENTICATED,
       [this](client::Client&, client::Client&) {
         client::Client anonymous = server_.NewClient("");
         return CreatePart(anonymous, PartRequest("p1"));
       }},
      {"wrong token", grpc::StatusCode::UNAUTHENTICATED,
       [this](client::Client&, client::Client&) {
         client::Client wrong = server_.NewClient("not-the-token");
         return CreatePart(wrong, PartRequest("p1"));
       }},
      {"cell token creates a part", grpc::StatusCode::PERMISSION_DENIED,
       [](client::Client&, client::Client& c0) { return CreatePart(c0, PartRequest("p1")); }},
      {"cell token reads another cell", grpc::StatusCode::PERMISSION_DENIED,
       [](client::Client&, client::Client& c0) {
         v1::GetCellRequest req;
         req.set_name("cells/c1");
         v1::Cell out;
         return c0.cells().GetCell(c0.NewContext().get(), req, &out);
       }},
      {"cell token writes another cell's calibration", grpc::StatusCode::PERMISSION_DENIED,
       [](client::Client&, client::Client& c0) {
         v1::CreateCalibrationRequest req;
         req.set_parent("cells/c1");
         req.set_calibration_id("evil");
         req.mutable_calibration()->set_kind(v1::CALIBRATION_KIND_SENSOR_TO_WORLD);
         SetPose(req.mutable_calibration()->mutable_x_ws(), {0, 0, 0}, {1, 0, 0, 0});
         v1::Calibration out;
         return c0.calibrations().CreateCalibration(c0.NewContext().get(), req, &out);
       }},
      {"cell token deletes a cell", grpc::StatusCode::PERMISSION_DENIED,
       [](client::Client&, client::Client& c0) {
         v1::DeleteCellRequest req;
         req.set_name("cells/c0");
         google::protobuf::Empty out;
         return c0.cells().DeleteCell(c0.NewContext().get(), req, &out);
       }},
  };
  client::Client admin = server_.NewClient();
  client::Client cell0 = server_.NewClient(cell_tokens_[0]);
  const std::string before = DatabaseFingerprint(dir_.file("binpick.db"));
  ASSERT_NE(before.find("parts/existing"), std::string::npos);
  for (const BadCase& bad : cases) {
    const grpc::Status status = bad.call(admin, cell0);
    EXPECT_EQ(status.error_code(), bad.expected) << bad.name << ": " << status.error_message();
    EXPECT_FALSE(status.error_message().empty()) << bad.name << ": the message says what was wrong";
    EXPECT_EQ(DatabaseFingerprint(dir_.file("binpick.db")), before) << bad.name << " changed the database";
  }
  EXPECT_EQ(server_.log().find("status=UNKNOWN"), std::string::npos) << "never UNKNOWN from our code";
}

}  // namespace
}  // namespace binpick::testing
