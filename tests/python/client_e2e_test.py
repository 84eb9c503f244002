#!/usr/bin/python3
"""The Python client against a real binpickd on a free loopback port with a temporary database.
Run by ctest: client_e2e_test.py BINPICKD BINPICK_SYNTH SOURCE_DIR STUBS_DIR"""
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

BINPICKD, SYNTH, SOURCE, STUBS = sys.argv[1:5]
sys.path[:0] = [STUBS, os.path.join(SOURCE, "clients", "python")]

import grpc  # noqa: E402

from binpick_client import Client, SERVICE_CONFIG, flange_pose, channel_target, plaintext_warning, calibrations_pb2, cells_pb2, common_pb2, parts_pb2, picks_pb2  # noqa: E402

TOKEN = "python-test-token"


class ServerTestCase(unittest.TestCase):
    """A test class with its own binpickd (cls.server) and temporary folder (cls.dir), both gone after it."""

    @classmethod
    def tearDownClass(cls):
        cls.server.terminate()
        cls.server.wait(10)
        shutil.rmtree(cls.dir)


class PythonClientE2E(ServerTestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="binpick-py-")
        port_file = os.path.join(cls.dir, "port")
        cls.server = subprocess.Popen([BINPICKD, "--listen", "127.0.0.1:0", "--db", os.path.join(cls.dir, "db"),
                                       "--admin-token", TOKEN, "--port-file", port_file, "--log-level", "warn"])
        for _ in range(200):
            if os.path.exists(port_file) and open(port_file).read().strip():
                break
            time.sleep(0.05)
        cls.client = Client("127.0.0.1:" + open(port_file).read().strip(), token=TOKEN)
        demo = os.path.join(SOURCE, "data", "demo")
        part = parts_pb2.Part(mesh=common_pb2.Mesh(data=open(os.path.join(demo, "l_pipe_joint.obj"), "rb").read(),
                                                  format=common_pb2.MESH_FORMAT_OBJ,
                                                  unit=common_pb2.LENGTH_UNIT_MILLIMETRE))
        g = part.grasp_points.add(name="arm_x_end")
        g.x_og.position_m.extend([0.022, -0.022, 0.02])
        g.x_og.quaternion_wxyz.extend([0.0, 0.7071068, 0.7071068, 0.0])
        cls.client.call(cls.client.parts.CreatePart, parts_pb2.CreatePartRequest(part_id="l-joint", part=part))
        cell = cls.client.call(cls.client.cells.CreateCell, cells_pb2.CreateCellRequest(
            cell_id="belt", cell=cells_pb2.Cell(default_part="parts/l-joint")))
        cls.cell_token = cell.token
        pairs = [l.split(",") for l in open(os.path.join(demo, "seed_table3_pairs.csv")) if l[0].isdigit()]
        cls.client.call(cls.client.calibrations.SolveHomography, calibrations_pb2.SolveHomographyRequest(
            parent="cells/belt", calibration_id="seed",
            pairs=[calibrations_pb2.PixelToPlanePair(u_px=float(u), v_px=float(v), x_mm=float(x), y_mm=float(y))
                   for u, v, x, y in pairs]))
        cls.image = os.path.join(cls.dir, "belt.png")
        subprocess.run([SYNTH, "conveyor", "--parts", "2", "--seed", "3", "--out", cls.image], check=True,
                       stdout=subprocess.DEVNULL)

    def test_lists_parts(self):
        self.assertEqual([p.name for p in self.client.list_parts()], ["parts/l-joint"])

    def test_plans_picks_with_the_cell_token_and_reports_an_outcome(self):
        cell = Client(self.client.address, token=self.cell_token)
        reply = cell.plan_picks(cell="cells/belt", image_png=open(self.image, "rb").read())
        self.assertEqual(reply.status, picks_pb2.PICK_STATUS_GRASPS_FOUND)
        self.assertEqual(len(reply.detections), 2)
        self.assertEqual(reply.grasps[0].rank, 1)
        self.assertEqual(len(reply.grasps[0].x_wt.quaternion_wxyz), 4)
        cell.report_outcome("cells/belt", "parts/l-joint", reply.grasps[0], success=True)
        stats = cell.call(cell.picks.GetPickStats, picks_pb2.GetPickStatsRequest(cell="cells/belt"))
        self.assertEqual(stats.successes, 1)
        # The same report sent again under its id (a retry) adds nothing; another report under it is refused.
        cell.report_outcome("cells/belt", "parts/l-joint", reply.grasps[0], success=True, report_id="py-1")
        cell.report_outcome("cells/belt", "parts/l-joint", reply.grasps[0], success=True, report_id="py-1")
        with self.assertRaises(grpc.RpcError) as caught:
            cell.report_outcome("cells/belt", "parts/l-joint", reply.grasps[0], success=False, report_id="py-1")
        self.assertEqual(caught.exception.code(), grpc.StatusCode.ALREADY_EXISTS)
        stats = cell.call(cell.picks.GetPickStats, picks_pb2.GetPickStatsRequest(cell="cells/belt"))
        self.assertEqual((stats.attempts, stats.successes), (2, 2))

    def test_errors_carry_the_grpc_code(self):
        with self.assertRaises(grpc.RpcError) as caught:
            self.client.call(self.client.parts.GetPart, parts_pb2.GetPartRequest(name="parts/nope"))
        self.assertEqual(caught.exception.code(), grpc.StatusCode.NOT_FOUND)
        anonymous = Client(self.client.address)
        with self.assertRaises(grpc.RpcError) as caught:
            anonymous.list_parts()
        self.assertEqual(caught.exception.code(), grpc.StatusCode.UNAUTHENTICATED)


def rotation_wxyz(q):
    """The rotation matrix (rows) of the unit quaternion q = [w, x, y, z]."""
    w, x, y, z = q
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]


def matrix(position, q):
    """The 4x4 rigid matrix (rows) of a position and a unit quaternion [w, x, y, z]."""
    R = rotation_wxyz(q)
    return [R[0] + [position[0]], R[1] + [position[1]], R[2] + [position[2]], [0.0, 0.0, 0.0, 1.0]]


def multiply(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def rigid_inverse(m):
    Rt = [[m[j][i] for j in range(3)] for i in range(3)]
    t = [-sum(Rt[i][k] * m[k][3] for k in range(3)) for i in range(3)]
    return [Rt[0] + [t[0]], Rt[1] + [t[1]], Rt[2] + [t[2]], [0.0, 0.0, 0.0, 1.0]]


class PythonClientEyeInHandE2E(ServerTestCase):
    """An eye-in-hand cell (active HAND_EYE calibration X_ES) on a real binpickd: plan_picks(x_we=...) with a depth
    image from binpick-synth maps the scan with X_WS = X_WE * X_ES, whether x_we is a 4x4 matrix or a position and a
    quaternion; without x_we the server refuses; a bad x_we is refused before anything is sent."""

    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="binpick-py-eih-")
        cls.server, address = start_binpickd(cls.dir, "server", os.path.join(cls.dir, "db"))
        cls.client = Client(address, token=TOKEN, timeout_s=60)
        demo = os.path.join(SOURCE, "data", "demo")
        part = parts_pb2.Part(mesh=common_pb2.Mesh(data=open(os.path.join(demo, "l_pipe_joint.obj"), "rb").read(),
                                                  format=common_pb2.MESH_FORMAT_OBJ,
                                                  unit=common_pb2.LENGTH_UNIT_MILLIMETRE))
        cls.client.call(cls.client.parts.CreatePart, parts_pb2.CreatePartRequest(part_id="l-joint", part=part))
        bin_ = cells_pb2.Bin(x_wb=common_pb2.Pose(position_m=[0, 0, 0], quaternion_wxyz=[1, 0, 0, 0]),
                             inner_size_m=[0.40, 0.30, 0.20])
        cls.client.call(cls.client.cells.CreateCell, cells_pb2.CreateCellRequest(
            cell_id="wrist", cell=cells_pb2.Cell(default_part="parts/l-joint", bin=bin_)))
        # The camera 80 mm beside the flange axis and 40 mm along it, turned 90 deg about the tool axis.
        half = math.sqrt(0.5)
        cls.X_ES = matrix([0.08, 0.01, 0.04], [half, 0.0, 0.0, half])
        x_es = common_pb2.Pose(position_m=[0.08, 0.01, 0.04], quaternion_wxyz=[half, 0.0, 0.0, half])
        calibration = calibrations_pb2.Calibration(kind=calibrations_pb2.CALIBRATION_KIND_HAND_EYE, x_es=x_es,
                                                   active=True,
                                                   hand_eye=calibrations_pb2.HandEyeResult(
                                                       mode=calibrations_pb2.HAND_EYE_MODE_EYE_IN_HAND))
        cls.client.call(cls.client.calibrations.CreateCalibration, calibrations_pb2.CreateCalibrationRequest(
            parent="cells/wrist", calibration_id="hand-eye", calibration=calibration))
        png = os.path.join(cls.dir, "bin.png")
        subprocess.run([SYNTH, "bin", "--mesh", os.path.join(demo, "l_pipe_joint.obj"), "--units", "mm",
                        "--instances", "4", "--seed", "3", "--out", png], check=True, stdout=subprocess.DEVNULL)
        k = json.load(open(os.path.join(cls.dir, "bin.json")))
        cls.depth = picks_pb2.DepthImage(data=open(png, "rb").read(), fx_px=k["fx_px"], fy_px=k["fy_px"],
                                         cx_px=k["cx_px"], cy_px=k["cy_px"], depth_scale_m=k["depth_scale_m"])
        # The flange pose that puts the camera where the renderer had it: X_WE = X_WS * X_ES^-1.
        cls.X_WS = matrix(k["X_WS"]["position_m"], k["X_WS"]["quaternion_wxyz"])
        cls.X_WE = multiply(cls.X_WS, rigid_inverse(cls.X_ES))

    def assertMapsWithTheFlangePose(self, reply):
        self.assertEqual(reply.frame, "W")
        self.assertEqual(reply.calibration, "cells/wrist/calibrations/hand-eye")
        used = matrix(reply.x_ws.position_m, reply.x_ws.quaternion_wxyz)
        for i in range(3):
            for j in range(4):
                self.assertAlmostEqual(used[i][j], self.X_WS[i][j], places=6)
        self.assertGreaterEqual(len(reply.detections), 1)

    def test_x_we_as_a_4x4_matrix_maps_the_scan_with_the_flange_pose_times_x_es(self):
        self.assertMapsWithTheFlangePose(self.client.plan_picks("cells/wrist", depth_image=self.depth, x_we=self.X_WE))

    def test_x_we_as_position_and_quaternion(self):
        pose = flange_pose(self.X_WE)
        x_we = (list(pose.position_m), list(pose.quaternion_wxyz))
        self.assertMapsWithTheFlangePose(self.client.plan_picks("cells/wrist", depth_image=self.depth, x_we=x_we))

    def test_without_x_we_the_wrist_cell_is_refused_saying_what_is_missing(self):
        with self.assertRaises(grpc.RpcError) as caught:
            self.client.plan_picks("cells/wrist", depth_image=self.depth)
        self.assertEqual(caught.exception.code(), grpc.StatusCode.FAILED_PRECONDITION)
        self.assertIn("x_we", caught.exception.details())

    def test_a_bad_x_we_is_refused_before_it_is_sent(self):
        skewed = [row[:] for row in self.X_WE]
        skewed[0][0] += 0.1
        nan = [row[:] for row in self.X_WE]
        nan[1][3] = float("nan")
        reflected = [[-x for x in row[:3]] + row[3:] for row in self.X_WE[:3]] + [self.X_WE[3]]
        for bad in (skewed, nan, reflected, ([0.1, 0.2, 0.3], [1.0, 0.0, 0.0, 0.5]), ([0.1, 0.2], [1, 0, 0, 0])):
            with self.assertRaises(ValueError):
                self.client.plan_picks("cells/wrist", depth_image=self.depth, x_we=bad)
        with self.assertRaises(ValueError):
            self.client.plan_picks("cells/wrist", x_we=self.X_WE)


def make_test_certificates(folder):
    """A CA and a server certificate for 127.0.0.1 signed by it, plus a second CA, made with the openssl CLI."""
    ec = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"]
    with open(os.path.join(folder, "server.ext"), "w") as ext:
        ext.write("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
    for args in (["req", "-x509"] + ec + ["-keyout", "ca.key", "-out", "ca.pem", "-days", "2", "-subj", "/CN=py-ca"],
                 ["req", "-x509"] + ec + ["-keyout", "o.key", "-out", "other_ca.pem", "-days", "2", "-subj", "/CN=o"],
                 ["req"] + ec + ["-keyout", "server.key", "-out", "server.csr", "-subj", "/CN=localhost"],
                 ["x509", "-req", "-in", "server.csr", "-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial",
                  "-out", "server.pem", "-days", "2", "-extfile", "server.ext"]):
        subprocess.run(["openssl"] + args, cwd=folder, check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)


class PythonClientTlsE2E(ServerTestCase):
    """binpickd serving TLS (--tls-cert/--tls-key): the client reaches it with the CA it trusts, not in clear and not
    with another CA; a plaintext client to a non-loopback address warns."""

    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="binpick-py-tls-")
        make_test_certificates(cls.dir)
        port_file = os.path.join(cls.dir, "port")
        cls.server = subprocess.Popen([BINPICKD, "--listen", "127.0.0.1:0", "--db", os.path.join(cls.dir, "db"),
                                       "--admin-token", TOKEN, "--port-file", port_file, "--log-level", "warn",
                                       "--tls-cert", os.path.join(cls.dir, "server.pem"),
                                       "--tls-key", os.path.join(cls.dir, "server.key")])
        for _ in range(200):
            if os.path.exists(port_file) and open(port_file).read().strip():
                break
            time.sleep(0.05)
        cls.address = "127.0.0.1:" + open(port_file).read().strip()

    def pem(self, name):
        return open(os.path.join(self.dir, name), "rb").read()

    def test_lists_parts_over_tls_with_the_trusted_ca(self):
        client = Client(self.address, token=TOKEN, tls=True, root_certificates=self.pem("ca.pem"), timeout_s=5)
        self.assertEqual(client.list_parts(), [])

    def test_refuses_another_ca_and_plaintext(self):
        for client in (Client(self.address, token=TOKEN, root_certificates=self.pem("other_ca.pem"), timeout_s=5),
                       Client(self.address, token=TOKEN, timeout_s=5)):
            with self.assertRaises(grpc.RpcError) as caught:
                client.list_parts()
            self.assertEqual(caught.exception.code(), grpc.StatusCode.UNAVAILABLE)

    def test_half_a_client_certificate_pair_is_refused(self):
        with self.assertRaises(ValueError):
            Client(self.address, tls=True, certificate_chain=b"-----BEGIN CERTIFICATE-----")

    def test_plaintext_to_a_network_address_warns(self):
        self.assertIn("WITHOUT TLS", plaintext_warning("10.1.2.3:50051"))
        self.assertIn("WITHOUT TLS", plaintext_warning("vision.plant:50051"))
        for address in ("127.0.0.1:50051", "localhost:1", "[::1]:1", "unix:/run/b.sock"):
            self.assertEqual(plaintext_warning(address), "", address)


def start_binpickd(folder, name, db):
    """A binpickd on a free loopback port with the database `db`; (process, address)."""
    port_file = os.path.join(folder, name + ".port")
    process = subprocess.Popen([BINPICKD, "--listen", "127.0.0.1:0", "--db", db, "--admin-token", TOKEN,
                                "--port-file", port_file, "--log-level", "warn"])
    for _ in range(400):
        if os.path.exists(port_file) and open(port_file).read().strip():
            break
        time.sleep(0.05)
    return process, "127.0.0.1:" + open(port_file).read().strip()


class PythonClientFailoverE2E(unittest.TestCase):
    """Two binpickd on one database: the client given both addresses balances over them and keeps answering when
    one is killed with SIGKILL (round robin + health checks + the retry policy in the service config)."""

    def test_a_replica_list_keeps_answering_while_one_replica_is_killed(self):
        folder = tempfile.mkdtemp(prefix="binpick-py-ha-")
        db = os.path.join(folder, "db")
        a, a_address = start_binpickd(folder, "a", db)
        b, b_address = start_binpickd(folder, "b", db)
        try:
            client = Client(a_address + "," + b_address, token=TOKEN, timeout_s=10)
            self.assertEqual(client.list_parts(), [])
            a.kill()
            a.wait(10)
            for _ in range(20):
                self.assertEqual(client.list_parts(), [])
        finally:
            for p in (a, b):
                if p.poll() is None:
                    p.terminate()
                    p.wait(10)
            shutil.rmtree(folder)

    def test_channel_target_and_the_service_config(self):
        self.assertEqual(channel_target("127.0.0.1:1,127.0.0.1:2"), "ipv4:127.0.0.1:1,127.0.0.1:2")
        self.assertEqual(channel_target("[::1]:1,[::1]:2"), "ipv6:[::1]:1,[::1]:2")
        self.assertEqual(channel_target("dns:///binpickd:50051"), "dns:///binpickd:50051")
        with self.assertRaises(ValueError):
            channel_target("a:1,b:2")
        config = json.loads(SERVICE_CONFIG)
        self.assertEqual(config["loadBalancingConfig"], [{"round_robin": {}}])
        retried = {(n["service"], n["method"]) for n in config["methodConfig"][0]["name"]}
        self.assertIn(("binpick.v1.PickService", "PlanPicks"), retried)
        self.assertIn(("binpick.v1.PickService", "ReportPickOutcome"), retried)  # idempotent by its report_id
        self.assertNotIn(("binpick.v1.PartService", "CreatePart"), retried)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]])
