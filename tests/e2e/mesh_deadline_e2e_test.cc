// Deadlines and cancellation inside the mesh uploads (CreatePart, CreateGripper) on a real binpickd (issue #14): a
// mesh import that runs past the call's deadline, or whose client cancels it, stops at its next check and stores
// nothing. The mesh is a real binary STL of 150 k separate triangles (7 MiB): assimp parses it and joins its
// vertices, the server converts it, hashes it and writes it.

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <regex>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/e2e_util.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;

// A binary STL of `n` triangles of 1 mm, each at its own place on a grid (so no two share a vertex).
std::string GridStl(int n) {
  std::string stl(80, ' ');
  const uint32_t count = static_cast<uint32_t>(n);
  stl.append(reinterpret_cast<const char*>(&count), 4);
  stl.reserve(84 + size_t{50} * n);
  const int side = 1 + static_cast<int>(std::sqrt(static_cast<double>(n)));
  for (int i = 0; i < n; ++i) {
    const int row = i / side;  // facets on a square grid, `side` to a row
    const float x = 2.0f * static_cast<float>(i % side), y = 2.0f * static_cast<float>(row);
    const float facet[12] = {0, 0, 1, x, y, 0, x + 1, y, 0, x, y + 1, 0};
    stl.append(reinterpret_cast<const char*>(facet), sizeof facet);
    stl.append(2, '\0');  // attribute byte count
  }
  return stl;
}

const std::string& BigStl() {
  static const std::string* stl = new std::string(GridStl(150'000));
  return *stl;
}

v1::Part BigPart() {
  v1::Part part = DemoPart();
  part.mutable_mesh()->set_format(v1::MESH_FORMAT_STL);
  part.mutable_mesh()->set_data(BigStl());
  return part;
}

// A gripper whose mesh and collision mesh are both the big STL: two imports, one after the other.
grpc::Status CreateBigGripper(client::Client& admin, const std::string& id, grpc::ClientContext* context) {
  v1::CreateGripperRequest req;
  req.set_gripper_id(id);
  *req.mutable_gripper() = DemoGripper();
  for (v1::Mesh* mesh : {req.mutable_gripper()->mutable_mesh(), req.mutable_gripper()->mutable_collision_mesh()}) {
    mesh->set_format(v1::MESH_FORMAT_STL);
    mesh->set_unit(v1::LENGTH_UNIT_MILLIMETRE);
    mesh->set_data(BigStl());
  }
  v1::Gripper out;
  return admin.grippers().CreateGripper(context, req, &out);
}

// `context`: from admin.NewContext() (it carries the token), its deadline moved to 110 s.
grpc::Status CreatePart(client::Client& admin, const std::string& id, grpc::ClientContext* context) {
  v1::CreatePartRequest req;
  req.set_part_id(id);
  *req.mutable_part() = BigPart();
  v1::Part out;
  return admin.parts().CreatePart(context, req, &out);
}

// A context with the client's token and a 110 s deadline.
std::unique_ptr<grpc::ClientContext> LongContext(client::Client& c) {
  std::unique_ptr<grpc::ClientContext> context = c.NewContext();
  context->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(110));
  return context;
}

grpc::StatusCode GetPartCode(client::Client& admin, const std::string& id) {
  v1::GetPartRequest req;
  req.set_name("parts/" + id);
  v1::Part out;
  return admin.parts().GetPart(admin.NewContext().get(), req, &out).error_code();
}

// The server's latency of the `nth` (0-based) logged call of `method` with `status`, ms; -1 when not logged (yet).
double LoggedLatencyMs(const std::string& log, const std::string& method, const std::string& status, int nth = 0) {
  const std::regex line("method=" + method + " .* status=" + status + " latency_ms=([0-9.]+)");
  int seen = 0;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), line); it != std::sregex_iterator(); ++it) {
    if (seen++ == nth) return std::stod((*it)[1]);
  }
  return -1;
}

double WaitForLatencyMs(const BinpickdProcess& server, const std::string& method, const std::string& status) {
  for (const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
       std::chrono::steady_clock::now() < until;) {
    const double ms = LoggedLatencyMs(server.log(), method, status);
    if (ms >= 0) return ms;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return -1;
}

TEST(MeshDeadlineE2E, ACreateGripperPastTheServersDeadlineStopsItsMeshImportsAndStoresNothing) {
  // First the whole call (no server cap), for scale: two imports, two hashes, the write.
  TempDir dir;
  BinpickdProcess uncapped(dir.file("u.db"), {"--max-deadline-s", "0", "--log-level", "info"});
  ASSERT_TRUE(uncapped.ok()) << uncapped.log();
  client::Client admin = uncapped.NewClient();
  const grpc::Status whole = CreateBigGripper(admin, "big", LongContext(admin).get());
  ASSERT_TRUE(whole.ok()) << whole.error_code() << " " << whole.error_message();
  const double whole_ms = WaitForLatencyMs(uncapped, "CreateGripper", "OK");
  ASSERT_GT(whole_ms, 0) << uncapped.log();
  // Then a server whose cap ends every call at 15 % of that (the client asks for 110 s): inside the first import.
  TempDir dir2;
  const std::string cap_s = std::to_string(0.15 * whole_ms / 1000);
  BinpickdProcess server(dir2.file("d.db"), {"--max-deadline-s", cap_s, "--log-level", "info"});
  ASSERT_TRUE(server.ok()) << server.log();
  client::Client admin2 = server.NewClient();
  const grpc::Status cut = CreateBigGripper(admin2, "big", LongContext(admin2).get());
  EXPECT_EQ(cut.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << cut.error_message();
  EXPECT_NE(cut.error_message().find("nothing was stored"), std::string::npos) << cut.error_message();
  v1::GetGripperRequest get;
  get.set_name("grippers/big");
  v1::Gripper got;
  EXPECT_EQ(admin2.grippers().GetGripper(admin2.NewContext().get(), get, &got).error_code(),
            grpc::StatusCode::NOT_FOUND)
      << "a call that ran out of time stored its gripper";
  const double cut_ms = WaitForLatencyMs(server, "CreateGripper", "DEADLINE_EXCEEDED");
  ASSERT_GT(cut_ms, 0) << server.log();
  std::printf("CreateGripper with two 150 k triangle STL meshes: whole %.0f ms; cut at %s s: answered after %.0f ms\n",
              whole_ms, cap_s.c_str(), cut_ms);
  // It stopped in its first import, so it did about half the work of the whole call or less.
  EXPECT_LT(cut_ms, 0.8 * whole_ms) << "the cut call did (nearly) all the work";
}

TEST(MeshDeadlineE2E, ACancelledCreatePartStopsItsMeshImportAndStoresNothing) {
  TempDir dir;
  BinpickdProcess server(dir.file("c.db"), {"--max-deadline-s", "0", "--log-level", "info"});
  ASSERT_TRUE(server.ok()) << server.log();
  client::Client admin = server.NewClient();
  const std::unique_ptr<grpc::ClientContext> context = LongContext(admin);
  grpc::Status cancelled;
  std::thread call([&] { cancelled = CreatePart(admin, "big", context.get()); });
  // The import has started (its log line), so the handler is running: cancel it there.
  const bool started = server.WaitForLog("mesh import: parts/big part.mesh", std::chrono::seconds(60));
  context->TryCancel();
  call.join();
  ASSERT_TRUE(started) << server.log();
  EXPECT_EQ(cancelled.error_code(), grpc::StatusCode::CANCELLED);
  const double cancelled_ms = WaitForLatencyMs(server, "CreatePart", "CANCELLED");
  EXPECT_GT(cancelled_ms, 0) << "the server's handler did not stop on the cancellation:\n" << server.log();
  EXPECT_EQ(GetPartCode(admin, "big"), grpc::StatusCode::NOT_FOUND) << "a cancelled call stored its part";
  // For scale, the whole call on the same server.
  const grpc::Status whole = CreatePart(admin, "big2", LongContext(admin).get());
  ASSERT_TRUE(whole.ok()) << whole.error_code() << " " << whole.error_message();
  const double whole_ms = WaitForLatencyMs(server, "CreatePart", "OK");
  std::printf("CreatePart of a 150 k triangle STL: whole %.0f ms; cancelled one stopped after %.0f ms\n", whole_ms,
              cancelled_ms);
  EXPECT_LT(cancelled_ms, whole_ms) << server.log();
}

}  // namespace
}  // namespace binpick::testing
