#pragma once
// The gRPC catalog services (parts, grippers, cells, calibrations): thin adapters over ResourceRepository that
// add the access rules. Thread-safe.

#include "binpick/v1/calibrations.grpc.pb.h"
#include "binpick/v1/cells.grpc.pb.h"
#include "binpick/v1/grippers.grpc.pb.h"
#include "binpick/v1/parts.grpc.pb.h"
#include "server/resource_repository.h"
#include "server/rpc_runner.h"

namespace binpick::server {

namespace v1 = binpick::v1;
using google::protobuf::Empty;
using grpc::ServerContext;
using grpc::Status;

class PartServiceImpl final : public v1::PartService::Service {
 public:
  PartServiceImpl(const RpcRunner* rpc, const ResourceRepository* repo) : rpc_(rpc), repo_(repo) {}
  Status GetPart(ServerContext* c, const v1::GetPartRequest* req, v1::Part* resp) override;
  Status ListParts(ServerContext* c, const v1::ListPartsRequest* req, v1::ListPartsResponse* resp) override;
  Status CreatePart(ServerContext* c, const v1::CreatePartRequest* req, v1::Part* resp) override;
  Status UpdatePart(ServerContext* c, const v1::UpdatePartRequest* req, v1::Part* resp) override;
  Status DeletePart(ServerContext* c, const v1::DeletePartRequest* req, Empty* resp) override;

 private:
  const RpcRunner* rpc_;
  const ResourceRepository* repo_;
};

class GripperServiceImpl final : public v1::GripperService::Service {
 public:
  GripperServiceImpl(const RpcRunner* rpc, const ResourceRepository* repo) : rpc_(rpc), repo_(repo) {}
  Status GetGripper(ServerContext* c, const v1::GetGripperRequest* req, v1::Gripper* resp) override;
  Status ListGrippers(ServerContext* c, const v1::ListGrippersRequest* req, v1::ListGrippersResponse* resp) override;
  Status CreateGripper(ServerContext* c, const v1::CreateGripperRequest* req, v1::Gripper* resp) override;
  Status UpdateGripper(ServerContext* c, const v1::UpdateGripperRequest* req, v1::Gripper* resp) override;
  Status DeleteGripper(ServerContext* c, const v1::DeleteGripperRequest* req, Empty* resp) override;

 private:
  const RpcRunner* rpc_;
  const ResourceRepository* repo_;
};

class CellServiceImpl final : public v1::CellService::Service {
 public:
  CellServiceImpl(const RpcRunner* rpc, const ResourceRepository* repo) : rpc_(rpc), repo_(repo) {}
  Status GetCell(ServerContext* c, const v1::GetCellRequest* req, v1::Cell* resp) override;
  Status ListCells(ServerContext* c, const v1::ListCellsRequest* req, v1::ListCellsResponse* resp) override;
  Status CreateCell(ServerContext* c, const v1::CreateCellRequest* req, v1::Cell* resp) override;
  Status UpdateCell(ServerContext* c, const v1::UpdateCellRequest* req, v1::Cell* resp) override;
  Status DeleteCell(ServerContext* c, const v1::DeleteCellRequest* req, Empty* resp) override;

 private:
  const RpcRunner* rpc_;
  const ResourceRepository* repo_;
};

class CalibrationServiceImpl final : public v1::CalibrationService::Service {
 public:
  CalibrationServiceImpl(const RpcRunner* rpc, const ResourceRepository* repo) : rpc_(rpc), repo_(repo) {}
  Status GetCalibration(ServerContext* c, const v1::GetCalibrationRequest* req, v1::Calibration* resp) override;
  Status ListCalibrations(ServerContext* c, const v1::ListCalibrationsRequest* req,
                          v1::ListCalibrationsResponse* resp) override;
  Status CreateCalibration(ServerContext* c, const v1::CreateCalibrationRequest* req, v1::Calibration* resp) override;
  Status UpdateCalibration(ServerContext* c, const v1::UpdateCalibrationRequest* req, v1::Calibration* resp) override;
  Status DeleteCalibration(ServerContext* c, const v1::DeleteCalibrationRequest* req, Empty* resp) override;
  Status SolveHomography(ServerContext* c, const v1::SolveHomographyRequest* req, v1::Calibration* resp) override;
  Status SolveSensorToWorld(ServerContext* c, const v1::SolveSensorToWorldRequest* req, v1::Calibration* resp) override;
  Status VerifySensorToWorld(ServerContext* c, const v1::VerifySensorToWorldRequest* req,
                             v1::CalibrationDrift* resp) override;
  // In calibration_solvers.cc.
  Status SolvePerArea(ServerContext* c, const v1::SolvePerAreaRequest* req, v1::Calibration* resp) override;
  Status SolveHandEye(ServerContext* c, const v1::SolveHandEyeRequest* req, v1::Calibration* resp) override;

 private:
  const RpcRunner* rpc_;
  const ResourceRepository* repo_;
};

}  // namespace binpick::server
