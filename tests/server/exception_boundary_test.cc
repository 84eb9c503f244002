// The RPC boundary turns every exception into INTERNAL with the method and request id (never UNKNOWN, never a
// dropped connection).

#include "server/exception_boundary.h"

#include <new>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "server/status_map.h"

namespace binpick::server {
namespace {

TEST(ExceptionBoundary, PassesTheBodysStatusThrough) {
  EXPECT_TRUE(CallCatchingExceptions("PlanPicks", 1, [] { return absl::OkStatus(); }).ok());
  EXPECT_EQ(CallCatchingExceptions("PlanPicks", 2, [] { return absl::NotFoundError("parts/x"); }).code(),
            absl::StatusCode::kNotFound);
}

TEST(ExceptionBoundary, TurnsAnExceptionIntoInternalNamingMethodAndRequest) {
  const absl::Status s = CallCatchingExceptions("PlanPicks", 42, []() -> absl::Status {
    throw std::runtime_error("vector::_M_range_check");
  });
  EXPECT_EQ(s.code(), absl::StatusCode::kInternal);
  const std::string message(s.message());
  EXPECT_NE(message.find("PlanPicks"), std::string::npos) << message;
  EXPECT_NE(message.find("request 42"), std::string::npos) << message;
  EXPECT_NE(message.find("vector::_M_range_check"), std::string::npos) << message;
  EXPECT_EQ(ToGrpcStatus(s).error_code(), grpc::StatusCode::INTERNAL);
}

TEST(ExceptionBoundary, CatchesOutOfMemoryAndThrowsOfAnyType) {
  EXPECT_EQ(CallCatchingExceptions("CreatePart", 3, []() -> absl::Status { throw std::bad_alloc(); }).code(),
            absl::StatusCode::kInternal);
  EXPECT_EQ(CallCatchingExceptions("CreatePart", 4, []() -> absl::Status { throw 7; }).code(),
            absl::StatusCode::kInternal);
}

}  // namespace
}  // namespace binpick::server
