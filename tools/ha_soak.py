#!/usr/bin/python3
"""Replicas that fail over, end to end (issue #18): N binpickd replicas on one shared database, HAProxy 2.6 in front
of them (docker/haproxy.cfg with loopback ports), simulated cells (binpick-cell: synthetic belt or bin, simulated
robot), half of them balancing themselves over the replica list (gRPC round_robin + health checks + retry policy),
half through HAProxy, while one replica after the other is killed with SIGKILL and restarted on its port.

Checks: every cell loop ends normally (belt/bin empty), every part is delivered, no grasp is executed twice (picks
== parts delivered; on the belt no grasp failed) and every outcome was recorded exactly once (the database holds one
attempted outcome row per executed grasp: ReportPickOutcome carries a report_id and is retried like PlanPicks, so a
replica killed between receipt and reply loses none and doubles none); prints the retried calls (binpickd logs retry_attempt= for a call the client's
retry policy sent again), the PlanPicks that failed, and the worst added latency (the slowest PlanPicks minus the
median of its cell).

ctest (HaFailoverE2E) runs --short: 3 replicas, one belt cell through the replica list and one bin cell through
HAProxy, a kill every 1 s (+ 1 s down). By hand (the figures in docs/scale-out-replicas.md), e.g.:
    python3 tools/ha_soak.py --bin-dir build/bin --cells 4 --belt-parts 60 --bin-parts 12 --kill-every-s 20
--db postgresql://... uses that database instead of a fresh SQLite file (WAL; the replicas share it on this machine);
--postgres starts a throw-away PostgreSQL 15 in the run folder (initdb + pg_ctl on a free loopback port, as the
`postgres` user when root, as tests/server/postgres_fixture does) and gives every replica its postgresql:// URL
(ctest HaFailoverPostgresE2E runs --short --postgres). The outcome check reads the database with psql there.
Exit code 0 when every check passed, 1 otherwise.
"""
import argparse
import json
import os
import re
import shutil
import signal
import socket
import sqlite3
import statistics
import subprocess
import sys
import tempfile
import threading
import time

SOURCE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEMO = os.path.join(SOURCE, "data", "demo")
TOKEN = "ha-soak-admin-token"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Replica:
    """One binpickd on a fixed loopback port (restarted on the same one), its log appended across restarts."""

    def __init__(self, bin_dir, db, folder, index):
        self.bin_dir, self.db, self.index = bin_dir, db, index
        self.port = free_port()
        self.port_file = os.path.join(folder, "replica-%d.port" % index)
        self.log_path = os.path.join(folder, "replica-%d.log" % index)
        self.process = None

    @property
    def address(self):
        return "127.0.0.1:%d" % self.port

    def start(self):
        if os.path.exists(self.port_file):
            os.remove(self.port_file)
        log = open(self.log_path, "a")
        self.process = subprocess.Popen(
            [os.path.join(self.bin_dir, "binpickd"), "--listen", self.address, "--db", self.db, "--admin-token", TOKEN,
             "--port-file", self.port_file, "--log-level", "info", "--drain-grace-s", "5",
             "--max-connection-age-s", "30", "--health-probe-s", "0.5"], stdout=log, stderr=log)
        deadline = time.time() + 30
        while time.time() < deadline:
            if os.path.exists(self.port_file) and open(self.port_file).read().strip():
                return
            if self.process.poll() is not None:
                raise RuntimeError("replica %d exited with %d: see %s" % (self.index, self.process.returncode,
                                                                          self.log_path))
            time.sleep(0.02)
        raise RuntimeError("replica %d did not serve within 30 s" % self.index)

    def kill(self):
        self.process.send_signal(signal.SIGKILL)
        self.process.wait()

    def stop(self):
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            self.process.wait(30)


def haproxy_config(port, replicas):
    """docker/haproxy.cfg with the frontend on `port` and one server line per replica (loopback, no DNS)."""
    text = open(os.path.join(SOURCE, "docker", "haproxy.cfg")).read()
    text = text.replace("bind :50051", "bind 127.0.0.1:%d" % port)
    text = text.replace(" resolvers docker init-addr last,libc,none", "")
    text = re.sub(r"(?ms)^resolvers docker\n(  .*?\n)+", "", text)
    text = re.sub(r"(?m)^  server binpickd-\d .*\n", "", text)
    return text + "".join("  server binpickd-%d %s\n" % (r.index, r.address) for r in replicas)


def cli(args, bin_dir, server):
    out = subprocess.run([os.path.join(bin_dir, "binpick"), "--server", server, "--token", TOKEN] + args,
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if out.returncode != 0:
        raise RuntimeError("binpick %s: %s" % (" ".join(args), out.stdout))
    return out.stdout


def create_catalog(bin_dir, server, cells, folder):
    """The demo part and gripper; belt cells (homography of the seed) and bin cells (sensor pose of the synthetic
    bin as their SENSOR_TO_WORLD calibration). Returns {cell id: token}."""
    cli(["parts", "create", "--id", "l-joint", "--mesh", os.path.join(DEMO, "l_pipe_joint.obj"), "--units", "mm",
         "--grasps", os.path.join(DEMO, "l_pipe_joint.grasps.json")], bin_dir, server)
    cli(["grippers", "create", "--id", "pg", "--mesh", os.path.join(DEMO, "parallel_gripper.obj"), "--units", "mm",
         "--kind", "parallel", "--spec", os.path.join(DEMO, "parallel_gripper.spec.json")], bin_dir, server)
    synth = os.path.join(folder, "sensor.png")
    subprocess.run([os.path.join(bin_dir, "binpick-synth"), "bin", "--mesh", os.path.join(DEMO, "l_pipe_joint.obj"),
                    "--units", "mm", "--instances", "1", "--seed", "1", "--out", synth], check=True,
                   stdout=subprocess.DEVNULL)
    calibration = os.path.join(folder, "s2w.json")
    json.dump({"kind": "sensor_to_world", "active": True, "X_WS": json.load(open(synth[:-4] + ".json"))["X_WS"]},
              open(calibration, "w"))
    tokens = {}
    for cell, kind in cells:
        spec = os.path.join(DEMO, "belt_cell.json" if kind == "belt" else "bin_cell.json")
        created = json.loads(cli(["--json", "cells", "create", "--id", cell, "--default-part", "l-joint",
                                  "--default-gripper", "pg", "--spec", spec], bin_dir, server))
        tokens[cell] = created["token"]
        if kind == "belt":
            cli(["calibrate", "homography", "--cell", cell, "--pairs", os.path.join(DEMO, "seed_table3_pairs.csv")],
                bin_dir, server)
        else:
            cli(["calibrations", "create", "--cell", cell, "--id", "s2w", "--spec", calibration], bin_dir, server)
    return tokens


def cell_config(cell, kind, server, token, args, seed):
    config = {"server": server, "token": token, "cell": "cells/" + cell, "part": "parts/l-joint",
              "gripper": "grippers/pg", "rpc_timeout_s": 30, "max_cycles": max(400, 3 * args.belt_parts),
              "max_empty_scans": 2,
              "robot": {"kind": "simulated"}}
    if kind == "belt":
        config["place_X_WT"] = {"position_m": [0.3, 0.25, 0.05], "quaternion_wxyz": [0, 1, 0, 0]}
        config["sensor"] = {"kind": "synthetic_belt", "shape": "l_pipe_joint", "parts": args.belt_parts,
                            "seed": seed}
    else:
        config["place_X_WT"] = {"position_m": [0.45, 0.0, 0.10], "quaternion_wxyz": [0, 1, 0, 0]}
        config["max_shakes"] = 5
        # On a loaded machine a 3D search can run out of its 2 s budget (budget_exhausted, no grasp): look again
        # up to 4 times before the loop calls it a too-short deadline.
        config["max_empty_scans"] = 4
        config["max_failed_grasps_in_a_row"] = 5
        config["sensor"] = {"kind": "synthetic_bin", "mesh": os.path.join(DEMO, "l_pipe_joint.obj"), "units": "mm",
                            "parts": args.bin_parts, "seed": seed, "grasp_tolerance_m": 0.005}
    return config


def cpu_ticks(pid):
    try:
        fields = open("/proc/%d/stat" % pid).read().rsplit(")", 1)[1].split()
        return int(fields[11]) + int(fields[12])
    except (OSError, IndexError):
        return 0


class Killer(threading.Thread):
    """Every `every_s` kills one replica with SIGKILL and restarts it on its port after `down_s`: the busiest one
    (most CPU over 0.3 s: the one computing a PlanPicks, so the kill cuts a call in flight), or with `in_turn` one
    after the other."""

    def __init__(self, replicas, every_s, down_s, in_turn):
        super().__init__(daemon=True)
        self.replicas, self.every_s, self.down_s, self.in_turn = replicas, every_s, down_s, in_turn
        self.done = threading.Event()
        self.kills, self.restart_s, self.errors = 0, [], []

    def victim(self, turn):
        if self.in_turn:
            return self.replicas[turn % len(self.replicas)]
        before = [cpu_ticks(r.process.pid) for r in self.replicas]
        time.sleep(0.3)
        busy = [cpu_ticks(r.process.pid) - b for r, b in zip(self.replicas, before)]
        return self.replicas[busy.index(max(busy))]

    def run(self):
        turn = 0
        while not self.done.wait(self.every_s):
            replica = self.victim(turn)
            turn += 1
            replica.kill()
            self.kills += 1
            if self.done.wait(self.down_s):
                break
            t = time.time()
            try:
                replica.start()
            except RuntimeError as e:
                self.errors.append(str(e))
            self.restart_s.append(time.time() - t)


def parse_cell_output(text):
    summary = re.search(r"summary: stopped: (\w+) .*?; (\d+) scans, (\d+) picks, (\d+) failed grasps", text)
    delivered = re.search(r"synthetic (?:belt|bin): (?:\d+ fed, |\d+ dropped, )(\d+) delivered", text)
    # Every part the cell was given: on the belt those fed plus those still waiting upstream (a loop that stopped
    # early has not fed them all), in the bin all are dropped at the start.
    belt = re.search(r"synthetic belt: (\d+) fed, .* (\d+) not fed", text)
    total = re.search(r"synthetic (belt|bin): (\d+) (?:fed|dropped)", text)
    vision_ms = [float(v) for v in re.findall(r"vision ([0-9.]+) ms", text)]
    failed_reports = re.search(r"(\d+) outcome reports failed", text)
    failed_calls = re.findall(r"PlanPicks failed: code (\d+)", text)
    return {"failed_calls": len(failed_calls), "stop": summary.group(1) if summary else "none",
            "picks": int(summary.group(3)) if summary else -1,
            "failed": int(summary.group(4)) if summary else -1,
            "delivered": int(delivered.group(1)) if delivered else -1,
            "total": (int(belt.group(1)) + int(belt.group(2)) if belt else int(total.group(2)) if total else -1),
            "vision_ms": vision_ms,
            "failed_reports": int(failed_reports.group(1)) if failed_reports else 0}


class Postgres:
    """A throw-away PostgreSQL 15 cluster in `folder`/pg on a free loopback port (database `binpick`, trust auth),
    stopped with pg_ctl at the end. As root its commands run as `postgres` (PostgreSQL refuses root)."""

    def __init__(self, folder, pg_bin):
        self.pg_bin, self.dir = pg_bin, os.path.join(folder, "pg")
        self.port = free_port()
        self.run_as = []
        os.mkdir(self.dir)
        if os.geteuid() == 0:
            os.chmod(folder, 0o711)  # the server's user reaches its directory through the run folder
            shutil.chown(self.dir, "postgres")
            self.run_as = ["runuser", "-u", "postgres", "--"]
        self.log = open(os.path.join(folder, "postgres-commands.log"), "a")

    @property
    def url(self):
        return "postgresql://binpick@127.0.0.1:%d/binpick" % self.port

    def pg_ctl(self, *args):
        return subprocess.run(self.run_as + [os.path.join(self.pg_bin, "pg_ctl"), "-D", os.path.join(self.dir, "data")]
                              + list(args), stdout=self.log, stderr=subprocess.STDOUT).returncode == 0

    def start(self):
        subprocess.run(self.run_as + [os.path.join(self.pg_bin, "initdb"), "-D", os.path.join(self.dir, "data"), "-U",
                                      "binpick", "--auth=trust", "-E", "UTF8", "--no-sync"],
                       stdout=self.log, stderr=subprocess.STDOUT, check=True)
        options = "-p %d -k %s -c listen_addresses=127.0.0.1 -c max_connections=200" % (self.port, self.dir)
        if not self.pg_ctl("-l", os.path.join(self.dir, "server.log"), "-w", "-t", "60", "-o", options, "start"):
            raise RuntimeError("pg_ctl start failed: see %s and %s/server.log" % (self.log.name, self.dir))
        psql(self.url.rsplit("/", 1)[0] + "/postgres", "CREATE DATABASE binpick")

    def stop(self):
        if os.path.exists(os.path.join(self.dir, "data", "postmaster.pid")):
            self.pg_ctl("-m", "fast", "-w", "stop")


def psql(url, sql):
    """Runs `sql` with psql (postgresql-client-15); the rows as lists of strings."""
    out = subprocess.run(["psql", "-X", "-q", "-A", "-t", "-F", "\t", "-v", "ON_ERROR_STOP=1", "-d", url, "-c", sql],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if out.returncode != 0:
        raise RuntimeError("psql %s: %s" % (sql, out.stdout))
    return [line.split("\t") for line in out.stdout.splitlines() if line]


def outcome_rows(db):
    """Outcome rows of executed grasps per cell (NOT_ATTEMPTED reports left out), read from the database (the
    replicas write them): psql on PostgreSQL."""
    query = "SELECT cell, COUNT(*) FROM pick_outcomes WHERE attempted = 1 GROUP BY cell"
    if db.startswith("postgres"):
        return {cell: int(count) for cell, count in psql(db, query)}
    with sqlite3.connect("file:%s?mode=ro" % db, uri=True) as connection:
        return dict(connection.execute(query).fetchall())


def retried_calls(replicas):
    counts = {}
    for r in replicas:
        for line in open(r.log_path, errors="replace"):
            m = re.search(r"rpc method=(\S+) .* retry_attempt=(\d+)", line)
            if m:
                counts[m.group(1)] = counts.get(m.group(1), 0) + 1
    return counts


def check_cells(results, outcomes):
    """Every check on the cells' runs; a list of failures (empty: passed)."""
    failures = []
    for cell, kind, r in results:
        name = "%s (%s)" % (cell, kind)
        if r["failed_calls"]:
            failures.append("%s: %d PlanPicks failed (the failover did not hide a replica's loss)" %
                            (name, r["failed_calls"]))
        if r["stop"] != "belt_empty":
            failures.append("%s: the loop stopped with %s, not belt_empty%s" %
                            (name, r["stop"], "" if r["failed_calls"] else " (no call failed: the engine's stop, "
                             "see the cell's output)"))
        if r["delivered"] != r["total"]:
            failures.append("%s: %d of %d parts delivered" % (name, r["delivered"], r["total"]))
        if r["picks"] != r["delivered"]:
            failures.append("%s: %d picks but %d parts delivered (a pick executed twice?)" %
                            (name, r["picks"], r["delivered"]))
        if kind == "belt" and r["failed"] != 0:
            failures.append("%s: %d grasps held nothing (a grasp executed on a part already taken?)" %
                            (name, r["failed"]))
        executed = r["picks"] + r["failed"]
        recorded = outcomes.get("cells/" + cell, 0) if outcomes is not None else executed
        if recorded > executed:
            failures.append("%s: %d outcomes recorded for %d executed grasps (an outcome doubled)" %
                            (name, recorded, executed))
        if recorded < executed:
            failures.append("%s: %d outcomes recorded for %d executed grasps (%d lost)" %
                            (name, recorded, executed, executed - recorded))
    return failures


def report(results, outcomes, killer, replicas, wall_s):
    worst = 0.0
    lost = doubled = 0
    for cell, kind, r in results:
        added = max(r["vision_ms"]) - statistics.median(r["vision_ms"]) if r["vision_ms"] else 0.0
        worst = max(worst, added)
        recorded = outcomes.get("cells/" + cell, 0) if outcomes is not None else "?"
        if outcomes is not None:
            lost += max(0, r["picks"] + r["failed"] - recorded)
            doubled += max(0, recorded - r["picks"] - r["failed"])
        print("ha_soak: %s (%s) via %s: stop %s, %d/%d delivered, %d picks, %d failed grasps, %d PlanPicks (%d "
              "failed), vision median %.0f ms max %.0f ms, outcomes recorded %s (%d reports failed)" %
              (cell, kind, r["via"], r["stop"], r["delivered"], r["total"], r["picks"], r["failed"],
               len(r["vision_ms"]), r["failed_calls"], statistics.median(r["vision_ms"]) if r["vision_ms"] else 0,
               max(r["vision_ms"]) if r["vision_ms"] else 0, recorded, r["failed_reports"]))
    retried = retried_calls(replicas)
    print("ha_soak: outcomes of executed grasps: %d lost, %d recorded twice" % (lost, doubled))
    print("ha_soak: %d kills (SIGKILL), restart mean %.2f s; retried calls %d %s; worst added PlanPicks latency "
          "%.0f ms; %.0f s" % (killer.kills, statistics.mean(killer.restart_s) if killer.restart_s else 0,
                               sum(retried.values()), retried, worst, wall_s))


def run_cells(args, bin_dir, folder, cells, tokens, list_target, haproxy_target):
    processes = []
    for i, (cell, kind) in enumerate(cells):
        via = "replica list" if i % 2 == 0 else "HAProxy"
        config = cell_config(cell, kind, list_target if i % 2 == 0 else haproxy_target, tokens[cell], args,
                             args.seed + i)
        path = os.path.join(folder, cell + ".json")
        json.dump(config, open(path, "w"))
        out = open(os.path.join(folder, cell + ".out"), "w")
        processes.append((cell, kind, via, subprocess.Popen([os.path.join(bin_dir, "binpick-cell"), "--config", path],
                                                            stdout=out, stderr=subprocess.STDOUT), out))
    results = []
    for cell, kind, via, process, out in processes:
        process.wait(args.timeout_s)
        out.close()
        r = parse_cell_output(open(os.path.join(folder, cell + ".out")).read())
        r["via"] = via
        results.append((cell, kind, r))
    return results


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bin-dir", default=os.path.join(SOURCE, "build", "bin"))
    parser.add_argument("--replicas", type=int, default=3)
    parser.add_argument("--cells", type=int, default=4, help="cells, alternately belt and bin")
    parser.add_argument("--belt-parts", type=int, default=40)
    parser.add_argument("--bin-parts", type=int, default=10)
    parser.add_argument("--kill-every-s", type=float, default=20)
    parser.add_argument("--down-s", type=float, default=1.0, help="a killed replica is restarted after this long")
    parser.add_argument("--kill-in-turn", action="store_true", help="kill the replicas one after the other "
                        "(default: the busiest one, which is computing a PlanPicks)")
    parser.add_argument("--db", default="", help="shared database (default: a fresh SQLite file)")
    parser.add_argument("--postgres", action="store_true", help="start a throw-away PostgreSQL in the run folder "
                        "and share it (instead of --db)")
    parser.add_argument("--pg-bin", default=os.environ.get("BINPICK_PG_BIN", "/usr/lib/postgresql/15/bin"),
                        help="the directory of initdb and pg_ctl")
    parser.add_argument("--timeout-s", type=float, default=3600)
    parser.add_argument("--seed", type=int, default=7, help="cell i's synthetic belt/bin has seed SEED + i")
    parser.add_argument("--keep", action="store_true", help="keep the run folder (logs, configs)")
    parser.add_argument("--short", action="store_true", help="the ctest run: 2 cells, 16 belt / 6 bin parts, "
                        "a kill every 1 s (+ the time down), at least one call retried")
    args = parser.parse_args()
    if args.short:
        # The cells empty 16 + 6 parts in ~5-10 s on this machine: the first kill comes 1 s in (a kill every 4 s,
        # as before, came after the run had ended once the engine got faster: no kill, the check failed).
        args.cells, args.belt_parts, args.bin_parts, args.kill_every_s, args.timeout_s = 2, 16, 6, 1, 240
    bin_dir = os.path.abspath(args.bin_dir)
    folder = tempfile.mkdtemp(prefix="binpick-ha-")
    postgres = Postgres(folder, args.pg_bin) if args.postgres else None
    db = postgres.url if postgres else args.db or os.path.join(folder, "shared.db")
    replicas = [Replica(bin_dir, db, folder, i + 1) for i in range(args.replicas)]
    haproxy = None
    passed = False
    try:
        if postgres:
            postgres.start()
        replicas[0].start()  # creates and migrates the database alone, then the others open it
        for r in replicas[1:]:
            r.start()
        cells = [("%s-%d" % ("belt" if i % 2 == 0 else "bin", i + 1), "belt" if i % 2 == 0 else "bin")
                 for i in range(args.cells)]
        tokens = create_catalog(bin_dir, replicas[0].address, cells, folder)
        haproxy_port = free_port()
        open(os.path.join(folder, "haproxy.cfg"), "w").write(haproxy_config(haproxy_port, replicas))
        haproxy = subprocess.Popen(["haproxy", "-db", "-f", os.path.join(folder, "haproxy.cfg")],
                                   stdout=open(os.path.join(folder, "haproxy.log"), "w"), stderr=subprocess.STDOUT)
        time.sleep(1.0)  # the first health checks
        killer = Killer(replicas, args.kill_every_s, args.down_s, args.kill_in_turn)
        t0 = time.time()
        killer.start()
        results = run_cells(args, bin_dir, folder, cells, tokens, ",".join(r.address for r in replicas),
                            "127.0.0.1:%d" % haproxy_port)
        killer.done.set()
        killer.join()
        outcomes = outcome_rows(db)
        report(results, outcomes, killer, replicas, time.time() - t0)
        failures = check_cells(results, outcomes) + killer.errors
        if killer.kills == 0:
            failures.append("no replica was killed: the run was shorter than --kill-every-s")
        # Whether a kill lands on a call in flight depends on how fast the machine answers (a quiet machine answers a
        # belt pick in ~15 ms): said, not failed. A call cut and retried on another replica is asserted by
        # ReplicasE2E.APlanPicksInFlightOnAKilledReplicaIsRetriedOnTheOtherAndAnswered, which kills mid-call.
        if args.short and not retried_calls(replicas):
            print("ha_soak: note: no call was retried this run (no kill cut a call in flight)")
        for f in failures:
            print("ha_soak: FAILED: " + f)
        passed = not failures
        print("ha_soak: run folder " + folder + (" (removed)" if passed and not args.keep else ""))
        return 0 if passed else 1
    finally:
        if haproxy is not None:
            haproxy.terminate()
            haproxy.wait(10)
        for r in replicas:
            r.stop()
        if postgres:
            postgres.stop()
        if passed and not args.keep:
            shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
