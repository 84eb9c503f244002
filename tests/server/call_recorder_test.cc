// CallRecorder (binpickd --record) on a real folder: one RecordedPlanPicks per file, per cell folder, sequence
// numbers continued across restarts, the per-cell bound kept by deleting the oldest, no temporary file left, refused
// calls not recorded, and a folder that cannot be written failing no call.

#include "server/call_recorder.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

namespace binpick::server {
namespace {

namespace fs = std::filesystem;
namespace v1 = binpick::v1;

class CallRecorderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "binpick-record-XXXXXX").string();
    dir_ = mkdtemp(tmpl.data());
  }
  void TearDown() override { fs::remove_all(dir_); }

  static v1::PlanPicksRequest Request(const std::string& cell, size_t cloud_bytes) {
    v1::PlanPicksRequest request;
    request.set_cell(cell);
    request.mutable_cloud()->set_points_xyz_f32(std::string(cloud_bytes, '\x01'));
    return request;
  }
  static v1::PlanPicksResponse Reply(int grasps) {
    v1::PlanPicksResponse reply;
    reply.set_status(v1::PICK_STATUS_GRASPS_FOUND);
    for (int i = 0; i < grasps; ++i) reply.add_grasps()->set_rank(i + 1);
    return reply;
  }
  std::vector<std::string> Files(const std::string& folder) const {
    std::vector<std::string> names;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(fs::path(dir_) / folder, ec)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
  v1::RecordedPlanPicks Read(const std::string& folder, const std::string& name) const {
    std::ifstream in(fs::path(dir_) / folder / name, std::ios::binary);
    std::stringstream bytes;
    bytes << in.rdbuf();
    v1::RecordedPlanPicks record;
    EXPECT_TRUE(record.ParseFromString(bytes.str())) << name;
    return record;
  }
  std::string dir_;
};

TEST_F(CallRecorderTest, WritesOneRecordPerCallInItsCellFolderAndContinuesTheSequenceAfterARestart) {
  {
    auto recorder = CallRecorder::Open({dir_});
    ASSERT_TRUE(recorder.ok()) << recorder.status();
    (*recorder)->Record(Request("cells/a", 100), grpc::Status::OK, Reply(2), std::chrono::milliseconds(120));
    (*recorder)->Record(Request("cells/b", 100), grpc::Status::OK, Reply(1), std::chrono::milliseconds(5));
    (*recorder)->Record(Request("cells/a", 100), grpc::Status(grpc::StatusCode::NOT_FOUND, "no part"), Reply(3),
                        std::chrono::milliseconds(1));
    (*recorder)->Flush();
    EXPECT_EQ((*recorder)->counts().written, 3);
  }
  EXPECT_EQ(Files("a"), (std::vector<std::string>{"000000000001.binpb", "000000000002.binpb"}));
  EXPECT_EQ(Files("b"), (std::vector<std::string>{"000000000001.binpb"}));
  const v1::RecordedPlanPicks first = Read("a", "000000000001.binpb");
  EXPECT_EQ(first.sequence(), 1u);
  EXPECT_EQ(first.request().cell(), "cells/a");
  EXPECT_EQ(first.request().cloud().points_xyz_f32().size(), 100u);
  EXPECT_EQ(first.status_code(), 0);
  EXPECT_EQ(first.response().grasps_size(), 2);
  EXPECT_EQ(first.server_duration().nanos(), 120000000);
  EXPECT_GT(first.answered_time().seconds(), 1700000000);
  const v1::RecordedPlanPicks failed = Read("a", "000000000002.binpb");
  EXPECT_EQ(failed.status_code(), static_cast<int>(grpc::StatusCode::NOT_FOUND));
  EXPECT_EQ(failed.status_message(), "no part");
  EXPECT_EQ(failed.response().grasps_size(), 0) << "a failed call's reply is not recorded";
  // A restart continues each folder's sequence, and a temporary file left by a crash is removed.
  { std::ofstream(fs::path(dir_) / "a" / "000000000003.binpb.tmp") << "half"; }
  auto again = CallRecorder::Open({dir_});
  ASSERT_TRUE(again.ok());
  (*again)->Record(Request("cells/a", 10), grpc::Status::OK, Reply(0), std::chrono::milliseconds(1));
  (*again)->Flush();
  EXPECT_EQ(Files("a"),
            (std::vector<std::string>{"000000000001.binpb", "000000000002.binpb", "000000000003.binpb"}));
  EXPECT_EQ(Read("a", "000000000003.binpb").sequence(), 3u);
}

TEST_F(CallRecorderTest, KeepsEachCellUnderItsBoundByDroppingTheOldestFirst) {
  CallRecorderOptions options{dir_};
  options.max_bytes_per_cell = 3500;  // three records of ~1 kB fit, a fourth does not
  auto recorder = CallRecorder::Open(options);
  ASSERT_TRUE(recorder.ok());
  for (int i = 0; i < 6; ++i) {
    (*recorder)->Record(Request("cells/a", 1000), grpc::Status::OK, Reply(1), std::chrono::milliseconds(1));
  }
  (*recorder)->Record(Request("cells/b", 1000), grpc::Status::OK, Reply(1), std::chrono::milliseconds(1));
  // One record larger than the whole bound is not written (and nothing is deleted for it).
  (*recorder)->Record(Request("cells/b", 5000), grpc::Status::OK, Reply(1), std::chrono::milliseconds(1));
  (*recorder)->Flush();
  EXPECT_EQ(Files("a"),
            (std::vector<std::string>{"000000000004.binpb", "000000000005.binpb", "000000000006.binpb"}));
  EXPECT_EQ(Files("b"), (std::vector<std::string>{"000000000001.binpb"}));
  int64_t bytes = 0;
  for (const std::string& f : Files("a")) bytes += fs::file_size(fs::path(dir_) / "a" / f);
  EXPECT_LE(bytes, options.max_bytes_per_cell);
  EXPECT_EQ((*recorder)->counts().evicted, 3);
  EXPECT_EQ((*recorder)->counts().dropped, 1);
}

TEST_F(CallRecorderTest, DoesNotRecordRefusedCallsAndKeepsNamesInsideTheFolder) {
  auto recorder = CallRecorder::Open({dir_});
  ASSERT_TRUE(recorder.ok());
  (*recorder)->Record(Request("cells/a", 10), grpc::Status(grpc::StatusCode::PERMISSION_DENIED, "not yours"),
                      Reply(0), std::chrono::milliseconds(1));
  (*recorder)->Record(Request("cells/a", 10), grpc::Status(grpc::StatusCode::UNAUTHENTICATED, "no token"), Reply(0),
                      std::chrono::milliseconds(1));
  (*recorder)->Record(Request("cells/../../etc", 10), grpc::Status::OK, Reply(0), std::chrono::milliseconds(1));
  (*recorder)->Record(Request("", 10), grpc::Status::OK, Reply(0), std::chrono::milliseconds(1));
  (*recorder)->Flush();
  EXPECT_TRUE(Files("a").empty());
  EXPECT_EQ(Files("_invalid_cell").size(), 1u);
  EXPECT_EQ(Files("_no_cell").size(), 1u);
  EXPECT_EQ(CallRecorder::CellFolder("cells/bin-2.a_b"), "bin-2.a_b");
  EXPECT_EQ(CallRecorder::CellFolder("cells/.hidden"), "_invalid_cell");
  EXPECT_EQ(CallRecorder::CellFolder("cells/a/b"), "_invalid_cell");
}

TEST_F(CallRecorderTest, AFolderThatCannotBeWrittenFailsNoCallAndIsCounted) {
  auto recorder = CallRecorder::Open({dir_});
  ASSERT_TRUE(recorder.ok());
  { std::ofstream(fs::path(dir_) / "a") << "a file where the cell folder would be"; }
  for (int i = 0; i < 3; ++i) {
    (*recorder)->Record(Request("cells/a", 10), grpc::Status::OK, Reply(1), std::chrono::milliseconds(1));
  }
  (*recorder)->Record(Request("cells/b", 10), grpc::Status::OK, Reply(1), std::chrono::milliseconds(1));
  (*recorder)->Flush();
  EXPECT_EQ((*recorder)->counts().write_errors, 3);
  EXPECT_EQ((*recorder)->counts().written, 1);
  EXPECT_EQ(Files("b").size(), 1u);
  // A folder that cannot be created is refused at start.
  const std::string blocked = (fs::path(dir_) / "a" / "sub").string();
  auto refused = CallRecorder::Open({blocked});
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.status().message().find(blocked), std::string::npos);
}

}  // namespace
}  // namespace binpick::server
