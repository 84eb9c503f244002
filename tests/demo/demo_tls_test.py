#!/usr/bin/python3
"""`bash tools/demo.sh --tls` end to end in a throw-away copy of the tree (tools/demo.sh, data/demo/; build/bin is
the real build, BINPICK_DEMO_NO_BUILD=1, binpickd on a free port): the CA is made at run time, binpickd serves
mutual TLS, the 2D and 3D picks and a binpick-cell run of the demo-bin cell go through it, and the server really
refuses plaintext and a client without a certificate. Run by ctest: demo_tls_test.py SOURCE_DIR BIN_DIR"""
import os
import re
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import unittest

SOURCE, BIN = (os.path.abspath(a) for a in sys.argv[1:3])


def read(path):
    with open(path) as f:
        return f.read()


class DemoOverTls(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.root = tempfile.mkdtemp(prefix="binpick-demo-tls-")
        os.makedirs(os.path.join(cls.root, "tools"))
        shutil.copy(os.path.join(SOURCE, "tools", "demo.sh"), os.path.join(cls.root, "tools", "demo.sh"))
        shutil.copytree(os.path.join(SOURCE, "data", "demo"), os.path.join(cls.root, "data", "demo"))
        os.makedirs(os.path.join(cls.root, "build"))
        os.symlink(BIN, os.path.join(cls.root, "build", "bin"))
        env = dict(os.environ, BINPICK_DEMO_NO_BUILD="1", BINPICK_LISTEN="127.0.0.1:0",
                   BINPICK_HTTP_LISTEN="127.0.0.1:0")
        env.pop("BINPICK_ADMIN_TOKEN", None)
        run = subprocess.run(["bash", os.path.join(cls.root, "tools", "demo.sh"), "--tls"], env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=600)
        cls.rc, cls.out = run.returncode, run.stdout
        cls.data = os.path.join(cls.root, "data")
        port_file = os.path.join(cls.data, "binpickd.port")
        cls.address = "127.0.0.1:" + read(port_file).strip() if os.path.exists(port_file) else ""

    @classmethod
    def tearDownClass(cls):
        pid_file = os.path.join(cls.data, "binpickd.pid")
        if os.path.exists(pid_file):
            try:
                os.kill(int(read(pid_file)), signal.SIGTERM)
            except ProcessLookupError:
                pass
        shutil.rmtree(cls.root)

    def binpick(self, *args):
        token = read(os.path.join(self.data, "admin-token")).strip()
        return subprocess.run([os.path.join(BIN, "binpick"), "--server", self.address, "--token", token,
                               "--timeout-s", "10"] + list(args), stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True, cwd=self.data, timeout=60)

    def test_the_demo_runs_over_mtls_with_a_ca_made_at_run_time(self):
        self.assertEqual(self.rc, 0, self.out)
        self.assertIn("demo: TLS with client certificates (mTLS), CA made for this run: data/tls/ca.pem", self.out)
        self.assertRegex(self.out, r"status PICK_STATUS_GRASPS_FOUND: 5 detections, \d+ grasps, \d+ rejected; image")
        self.assertRegex(self.out, r"status PICK_STATUS_\w+: \d+ detections, \d+ grasps, \d+ rejected; frame W")
        for name in ("ca.key", "server.key", "client.key"):
            mode = stat.S_IMODE(os.stat(os.path.join(self.data, "tls", name)).st_mode)
            self.assertEqual(mode & 0o077, 0, "%s is readable by others: %o" % (name, mode))

    def test_the_demo_cell_loop_picks_over_mtls(self):
        self.assertEqual(self.rc, 0, self.out)
        log = read(os.path.join(self.data, "demo-bin-cell-tls.log"))
        self.assertRegex(log, r"synthetic bin: 3 dropped, 3 delivered, 0 left in the bin", log[-2000:])
        self.assertIn('"tls": true', read(os.path.join(self.data, "demo-bin-cell-tls.json")))

    def test_the_demo_server_refuses_plaintext_and_a_client_without_a_certificate(self):
        self.assertEqual(self.rc, 0, self.out)
        tls = ["--tls", "--ca-cert", "tls/ca.pem"]
        client = ["--client-cert", "tls/client.pem", "--client-key", "tls/client.key"]
        ok = self.binpick(*(tls + client + ["parts", "list"]))
        self.assertEqual(ok.returncode, 0, ok.stdout)
        self.assertIn("demo-l-joint", ok.stdout)
        for refused in (["parts", "list"], tls + ["parts", "list"]):
            r = self.binpick(*refused)
            self.assertEqual(r.returncode, 14, " ".join(refused) + ": " + r.stdout)  # UNAVAILABLE: no handshake


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]])
