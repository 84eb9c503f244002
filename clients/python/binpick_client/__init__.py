"""Python client of binpickd for cell PCs (Debian's python3 + python3-grpcio).

    from binpick_client import Client
    client = Client("127.0.0.1:50051", token="...")
    reply = client.plan_picks(cell="cells/belt", image_png=open("frame.png", "rb").read())
    best = reply.grasps[0]          # X_WT: best.x_wt.position_m, best.x_wt.quaternion_wxyz

The generated stubs (binpick/v1/*_pb2*.py) must be importable: the build writes them to build/python
(cmake target binpick_python_stubs); add that folder and clients/python to PYTHONPATH.
"""

import ipaddress
import json
import math
import sys
import uuid

import grpc

from binpick.v1 import calibrations_pb2, calibrations_pb2_grpc, cells_pb2, cells_pb2_grpc
from binpick.v1 import common_pb2, grippers_pb2_grpc, parts_pb2, parts_pb2_grpc, picks_pb2, picks_pb2_grpc

__all__ = ["Client", "flange_pose", "plaintext_warning", "channel_target", "channel_options", "SERVICE_CONFIG", "common_pb2", "parts_pb2", "cells_pb2", "calibrations_pb2", "picks_pb2"]


def _target_host(address):
    for scheme in ("dns:///", "dns:", "ipv4:", "ipv6:"):
        if address.startswith(scheme):
            address = address[len(scheme):]
            break
    if address.startswith("["):
        return address[1:address.find("]")]
    if address.count(":") == 1:
        return address.split(":")[0]
    return address


# The calls that change nothing, retried on UNAVAILABLE on another replica (the C++ client's ServiceConfigJson,
# clients/cpp/binpick_client.h): reads, GetPickStats, VerifySensorToWorld and PlanPicks (it moves no robot and
# writes nothing), and ReportPickOutcome, idempotent by its report_id (report_outcome always sets one). Writes and
# Solve* are not retried.
_RETRIED = (("PartService", ("GetPart", "ListParts")), ("GripperService", ("GetGripper", "ListGrippers")),
            ("CellService", ("GetCell", "ListCells")),
            ("CalibrationService", ("GetCalibration", "ListCalibrations", "VerifySensorToWorld")),
            ("PickService", ("PlanPicks", "GetPickStats", "ReportPickOutcome")))

SERVICE_CONFIG = json.dumps({
    "loadBalancingConfig": [{"round_robin": {}}],
    "healthCheckConfig": {"serviceName": ""},
    "methodConfig": [{
        "name": [{"service": "binpick.v1." + service, "method": m} for service, methods in _RETRIED for m in methods],
        "retryPolicy": {"maxAttempts": 5, "initialBackoff": "0.1s", "maxBackoff": "1s", "backoffMultiplier": 2,
                        "retryableStatusCodes": ["UNAVAILABLE"]},
    }],
})


def _ip_family(host_port):
    host = _target_host(host_port)
    if ":" not in host_port:
        return 0
    try:
        version = ipaddress.ip_address(host).version
    except ValueError:
        return 0
    return version if version == 4 or host_port.startswith("[") else 0


def channel_target(address):
    """The gRPC target for `address`: one "host:port", a target with a scheme ("dns:///name:port",
    "ipv4:a:p,b:p") as it is, or a comma list of IP addresses -> "ipv4:" / "ipv6:" + the list. ValueError for a
    list with a host name in it (use one dns:/// name that resolves to every replica)."""
    if "," not in address or address.split(":")[0] in ("dns", "ipv4", "ipv6", "unix", "unix-abstract", "vsock"):
        return address
    addresses = address.split(",")
    family = _ip_family(addresses[0])
    for a in addresses:
        if _ip_family(a) == 0 or _ip_family(a) != family:
            raise ValueError('server list "%s": "%s" is not an IP address with a port of the same family as the '
                             'first; for names use one dns:///name:port that resolves to every replica' % (address, a))
    return ("ipv4:" if family == 4 else "ipv6:") + address


def channel_options(max_message_mib=256):
    """Channel options of every binpick channel: message limits, the service config (round robin over the healthy
    replicas, retries of the calls that change nothing), keepalive, a retry buffer that holds a whole request."""
    return [("grpc.max_send_message_length", max_message_mib << 20),
            ("grpc.max_receive_message_length", max_message_mib << 20),
            ("grpc.service_config", SERVICE_CONFIG),
            ("grpc.keepalive_time_ms", 20000), ("grpc.keepalive_timeout_ms", 10000),
            ("grpc.keepalive_permit_without_calls", 1), ("grpc.http2.max_pings_without_data", 0),
            ("grpc.per_rpc_retry_buffer_size", max_message_mib << 20)]


def _addresses(target):
    for scheme in ("ipv4:", "ipv6:"):
        if target.startswith(scheme):
            return target[len(scheme):].split(",")
    return [target]


def plaintext_warning(address):
    """A warning text when connecting to `address` without TLS would cross a network (not loopback), else ""."""
    if address.startswith("unix:"):
        return ""
    try:
        addresses = _addresses(channel_target(address))
    except ValueError:
        addresses = [address]
    hosts = [_target_host(a) for a in addresses]
    if all(host in ("localhost", "::1") or host.startswith("127.") for host in hosts):
        return ""
    return ("WARNING: connecting to " + address + " WITHOUT TLS: the token and every grasp cross the network in "
            "clear and anyone on it can read or forge them; pass tls=True (and root_certificates)")


def _quaternion_wxyz(R):
    """The unit quaternion (w, x, y, z) of the rotation matrix R (3 rows of 3), w >= 0."""
    trace = R[0][0] + R[1][1] + R[2][2]
    candidates = [(1 + trace, 0), (1 + R[0][0] - R[1][1] - R[2][2], 1), (1 - R[0][0] + R[1][1] - R[2][2], 2),
                  (1 - R[0][0] - R[1][1] + R[2][2], 3)]
    big, which = max(candidates)
    s = 2 * math.sqrt(big)
    if which == 0:
        q = [s / 4, (R[2][1] - R[1][2]) / s, (R[0][2] - R[2][0]) / s, (R[1][0] - R[0][1]) / s]
    elif which == 1:
        q = [(R[2][1] - R[1][2]) / s, s / 4, (R[0][1] + R[1][0]) / s, (R[0][2] + R[2][0]) / s]
    elif which == 2:
        q = [(R[0][2] - R[2][0]) / s, (R[0][1] + R[1][0]) / s, s / 4, (R[1][2] + R[2][1]) / s]
    else:
        q = [(R[1][0] - R[0][1]) / s, (R[0][2] + R[2][0]) / s, (R[1][2] + R[2][1]) / s, s / 4]
    return [-c for c in q] if q[0] < 0 else q


def _rigid_matrix_error(m):
    """Why the 4x4 `m` (rows) is not a rigid transform, or ""."""
    if len(m) != 4 or any(len(row) != 4 for row in m):
        return "must be 4 rows of 4 numbers"
    if not all(math.isfinite(x) for row in m for x in row):
        return "every number must be finite"
    R = [row[:3] for row in m[:3]]
    for i in range(3):
        for j in range(3):
            dot = sum(R[k][i] * R[k][j] for k in range(3))
            if abs(dot - (1.0 if i == j else 0.0)) > 1e-4:
                return "the rotation block is not orthonormal"
    det = (R[0][0] * (R[1][1] * R[2][2] - R[1][2] * R[2][1]) - R[0][1] * (R[1][0] * R[2][2] - R[1][2] * R[2][0]) +
           R[0][2] * (R[1][0] * R[2][1] - R[1][1] * R[2][0]))
    if det < 0:
        return "the rotation block is a reflection (determinant -1)"
    if [float(x) for x in m[3]] != [0.0, 0.0, 0.0, 1.0]:
        return "the last row must be 0, 0, 0, 1"
    return ""


def flange_pose(x_we):
    """binpick.v1.Pose of the flange pose X_WE (eye-in-hand PlanPicks): a binpick.v1.Pose as it is, a 4x4 rigid
    matrix (rows; translation in metres) or a pair (position_m [x, y, z], quaternion_wxyz [w, x, y, z], unit).
    ValueError naming what is wrong (NaN, not rigid, a quaternion off norm 1): a bad number never reaches a robot."""
    if isinstance(x_we, common_pb2.Pose):
        return x_we
    rows = [list(row) for row in x_we]
    if len(rows) == 4:
        why = _rigid_matrix_error(rows)
        if why:
            raise ValueError("x_we: the 4x4 matrix " + why)
        return common_pb2.Pose(position_m=[rows[0][3], rows[1][3], rows[2][3]],
                               quaternion_wxyz=_quaternion_wxyz([row[:3] for row in rows[:3]]))
    if len(rows) != 2 or len(rows[0]) != 3 or len(rows[1]) != 4:
        raise ValueError("x_we: give a binpick.v1.Pose, a 4x4 matrix or (position_m [3], quaternion_wxyz [4])")
    position, quaternion = rows
    if not all(math.isfinite(x) for x in position + quaternion):
        raise ValueError("x_we: every number must be finite")
    if abs(math.sqrt(sum(x * x for x in quaternion)) - 1.0) > 1e-4:
        raise ValueError("x_we: quaternion_wxyz must have norm 1")
    return common_pb2.Pose(position_m=position, quaternion_wxyz=quaternion)


class Client:
    """One channel to binpickd with the bearer token on every call. Thread-safe like its gRPC channel."""

    def __init__(self, address="127.0.0.1:50051", token=None, timeout_s=30.0, max_message_mib=256,
                 root_certificates=None, tls=False, private_key=None, certificate_chain=None):
        """tls (or root_certificates) connects with TLS; root_certificates: PEM bytes of the CA that signed the
        server's certificate (None = the system's roots); private_key + certificate_chain: PEM bytes of this
        client's key and certificate (mTLS, for a server started with --tls-client-ca), both or neither.
        Without TLS to an address that is not loopback a loud warning goes to stderr (tokens cross in clear)."""
        self.address = address
        target = channel_target(address)
        options = channel_options(max_message_mib)
        if (private_key is None) != (certificate_chain is None):
            raise ValueError("private_key and certificate_chain go together (mTLS)")
        tls = tls or root_certificates is not None or certificate_chain is not None
        if tls:
            credentials = grpc.ssl_channel_credentials(root_certificates=root_certificates, private_key=private_key,
                                                       certificate_chain=certificate_chain)
            self.channel = grpc.secure_channel(target, credentials, options)
        else:
            warning = plaintext_warning(address)
            if warning:
                sys.stderr.write("binpick_client: " + warning + "\n")
            self.channel = grpc.insecure_channel(target, options)
        self.metadata = [("authorization", "Bearer " + token)] if token else []
        self.timeout_s = timeout_s
        self.parts = parts_pb2_grpc.PartServiceStub(self.channel)
        self.grippers = grippers_pb2_grpc.GripperServiceStub(self.channel)
        self.cells = cells_pb2_grpc.CellServiceStub(self.channel)
        self.calibrations = calibrations_pb2_grpc.CalibrationServiceStub(self.channel)
        self.picks = picks_pb2_grpc.PickServiceStub(self.channel)

    def call(self, method, request):
        """Calls a stub method with the token and the deadline; raises grpc.RpcError with code() and details()."""
        return method(request, metadata=self.metadata, timeout=self.timeout_s)

    def plan_picks(self, cell, image_png=None, part="", gripper="", max_detections=0, debug_png=False, cloud=None,
                   depth_image=None, x_we=None):
        """PlanPicks for one of: a 2D camera image (image_png: PNG or JPEG bytes), a point cloud (cloud:
        binpick.v1.PointCloud) or a depth image (depth_image: binpick.v1.DepthImage). x_we: for an eye-in-hand
        cell, the flange pose in world at capture (from the robot), as a binpick.v1.Pose, a 4x4 matrix (rows,
        translation in metres) or (position_m, quaternion_wxyz); see flange_pose(). Returns
        binpick.v1.PlanPicksResponse."""
        if sum(x is not None for x in (image_png, cloud, depth_image)) != 1:
            raise ValueError("plan_picks: give exactly one of image_png, cloud, depth_image")
        request = picks_pb2.PlanPicksRequest(cell=cell, part=part, gripper=gripper, max_detections=max_detections,
                                             debug_png=debug_png)
        if image_png is not None:
            request.image.data = image_png
        elif cloud is not None:
            request.cloud.CopyFrom(cloud)
        else:
            request.depth_image.CopyFrom(depth_image)
        if x_we is not None:
            request.x_we.CopyFrom(flange_pose(x_we))
        return self.call(self.picks.PlanPicks, request)

    def report_outcome(self, cell, part, grasp, success, reason="", report_id=None):
        """Tells the server how an executed grasp (a PlanPicksResponse.grasps entry) went. `report_id` (default: a
        new random UUID) makes it idempotent: the retry policy may send it again, also to another replica, and the
        server keeps one row; pass the same id to send the same report again by hand."""
        request = picks_pb2.ReportPickOutcomeRequest(cell=cell, part=part, grasp_point=grasp.grasp_point,
                                                     x_wt=grasp.x_wt, success=success, reason=reason,
                                                     report_id=report_id or uuid.uuid4().hex)
        return self.call(self.picks.ReportPickOutcome, request)

    def list_parts(self, page_size=100):
        """All parts (follows next_page_token)."""
        parts, token = [], ""
        while True:
            reply = self.call(self.parts.ListParts, parts_pb2.ListPartsRequest(page_size=page_size, page_token=token))
            parts.extend(reply.parts)
            token = reply.next_page_token
            if not token:
                return parts
