// Disk faults seen through the real services on a real gRPC server on loopback (in-process, so the store can sit
// on the fault-injecting VFS): a failed write gets its specific code and message, token checks and reads go on.

#include <unistd.h>

#include <filesystem>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "binpick/v1/cells.grpc.pb.h"
#include "server/auth.h"
#include "server/resource_repository.h"
#include "server/resource_services.h"
#include "server/rpc_runner.h"
#include "server/store/store.h"
#include "tests/server/fault_vfs.h"

namespace binpick::server {
namespace {

namespace v1 = binpick::v1;
using binpick::testing::FaultVfs;
using binpick::testing::WriteFault;

constexpr char kAdmin[] = "admin-token";

class StoreFaultsOverGrpcTest : public ::testing::Test {
 protected:
  void SetUp() override {
    FaultVfs::Get().Clear();
    std::string tmpl = (std::filesystem::temp_directory_path() / "binpick-grpc-faults-XXXXXX").string();
    dir_ = mkdtemp(tmpl.data());
    store::StoreOptions options;
    options.path = dir_ + "/store.db";
    options.vfs = FaultVfs::kName;
    absl::StatusOr<std::unique_ptr<store::Store>> opened = store::Store::Open(options);
    ASSERT_TRUE(opened.ok()) << opened.status();
    store_ = *std::move(opened);
    auth_ = std::make_unique<Authenticator>(store_.get(), kAdmin, false);
    rpc_ = std::make_unique<RpcRunner>(auth_.get());
    repo_ = std::make_unique<ResourceRepository>(store_.get(), MeshImportLimits{});
    cells_ = std::make_unique<CellServiceImpl>(rpc_.get(), repo_.get());
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(cells_.get());
    server_ = builder.BuildAndStart();
    ASSERT_NE(server_, nullptr);
    stub_ = v1::CellService::NewStub(
        grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()));
  }
  void TearDown() override {
    FaultVfs::Get().Clear();
    if (server_ != nullptr) server_->Shutdown();
    std::filesystem::remove_all(dir_);
  }
  std::unique_ptr<grpc::ClientContext> Context(const std::string& token) {
    auto context = std::make_unique<grpc::ClientContext>();
    context->AddMetadata("authorization", "Bearer " + token);
    context->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
    return context;
  }
  grpc::Status CreateCell(const std::string& id, v1::Cell* out) {
    v1::CreateCellRequest req;
    req.set_cell_id(id);
    return stub_->CreateCell(Context(kAdmin).get(), req, out);
  }
  // The cell's own token reads it; the admin lists the cells.
  void ExpectReadsWork(const std::string& cell_token, int cells) {
    v1::GetCellRequest get;
    get.set_name("cells/base");
    v1::Cell cell;
    const grpc::Status got = stub_->GetCell(Context(cell_token).get(), get, &cell);
    EXPECT_TRUE(got.ok()) << got.error_code() << " " << got.error_message();
    v1::ListCellsResponse list;
    const grpc::Status listed = stub_->ListCells(Context(kAdmin).get(), v1::ListCellsRequest(), &list);
    EXPECT_TRUE(listed.ok()) << listed.error_message();
    EXPECT_EQ(list.cells_size(), cells);
  }

  std::string dir_;
  std::unique_ptr<store::Store> store_;
  std::unique_ptr<Authenticator> auth_;
  std::unique_ptr<RpcRunner> rpc_;
  std::unique_ptr<ResourceRepository> repo_;
  std::unique_ptr<CellServiceImpl> cells_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<v1::CellService::Stub> stub_;
};

TEST_F(StoreFaultsOverGrpcTest, DiskFullAndIoErrorsGiveTheirCodesWhileTokensAndReadsKeepWorking) {
  v1::Cell base;
  ASSERT_TRUE(CreateCell("base", &base).ok());
  const std::string token = base.token();

  FaultVfs::Get().FailWritesAfter(0, WriteFault::kDiskFull);
  v1::Cell refused;
  grpc::Status full = CreateCell("new", &refused);
  EXPECT_EQ(full.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << full.error_message();
  EXPECT_NE(full.error_message().find("disk is full"), std::string::npos) << full.error_message();
  ExpectReadsWork(token, 1);

  FaultVfs::Get().Clear();
  FaultVfs::Get().FailWritesAfter(0, WriteFault::kIoError);
  grpc::Status io = CreateCell("new", &refused);
  EXPECT_EQ(io.error_code(), grpc::StatusCode::UNAVAILABLE) << io.error_message();
  EXPECT_NE(io.error_message().find("retry"), std::string::npos) << io.error_message();
  ExpectReadsWork(token, 1);

  FaultVfs::Get().Clear();  // the disk is back: the retried write goes through
  v1::Cell created;
  const grpc::Status retried = CreateCell("new", &created);
  EXPECT_TRUE(retried.ok()) << retried.error_message();
  ExpectReadsWork(token, 2);
}

}  // namespace
}  // namespace binpick::server
