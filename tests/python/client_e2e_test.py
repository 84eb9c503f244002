#!/usr/bin/python3
"""The Python client against a real binpickd on a free loopback port with a temporary database.
Run by ctest: client_e2e_test.py BINPICKD BINPICK_SYNTH SOURCE_DIR STUBS_DIR"""
import json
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

from binpick_client import Client, SERVICE_CONFIG, channel_target, plaintext_warning, calibrations_pb2, cells_pb2, common_pb2, parts_pb2, picks_pb2  # noqa: E402

TOKEN = "python-test-token"


class PythonClientE2E(unittest.TestCase):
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

    @classmethod
    def tearDownClass(cls):
        cls.server.terminate()
        cls.server.wait(10)
        shutil.rmtree(cls.dir)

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


class PythonClientTlsE2E(unittest.TestCase):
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

    @classmethod
    def tearDownClass(cls):
        cls.server.terminate()
        cls.server.wait(10)
        shutil.rmtree(cls.dir)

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
