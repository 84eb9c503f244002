#!/usr/bin/python3
"""The deployment files checked without a cluster (ctest DeploymentFilesAreConsistent):
deploy_files_test.py BINPICKD SOURCE_DIR [--self-test]

docker/compose.ha.yaml, docker/haproxy.cfg and deploy/kubernetes/*.yaml are loaded (python3-yaml) and checked
against each other and against binpickd itself: every BINPICK_* variable they set is one binpickd reads (its --help
lists them), the ports agree (BINPICK_LISTEN, containerPort, Service targetPort, probes, HAProxy's server lines),
the probes are native gRPC ones, selectors match the pod labels, Secret keys referenced exist, grace periods are
longer than the drain grace. `haproxy -c` checks docker/haproxy.cfg when haproxy is installed, `docker compose
config -q` the compose file when docker compose is. --self-test plants faults in copies and expects each found.
"""
import copy
import os
import re
import shutil
import subprocess
import sys

import yaml

BINPICKD, SOURCE = sys.argv[1], sys.argv[2]


def binpickd_env_names():
    text = subprocess.run([BINPICKD, "--help"], stdout=subprocess.PIPE, text=True, check=True).stdout
    return set(re.findall(r"\(Env:(BINPICK_[A-Z0-9_]+)\)", text))


def listen_port(env):
    return int(str(env["BINPICK_LISTEN"]).rsplit(":", 1)[1])


def check_env(where, env, known, errors):
    for name in env:
        if name.startswith("BINPICK_") and name not in known:
            errors.append("%s: %s is not a variable binpickd reads (binpickd --help)" % (where, name))


def check_compose(compose, haproxy_cfg, known, errors):
    services = compose.get("services", {})
    replicas = {n: s for n, s in services.items() if n.startswith("binpickd")}
    if len(replicas) != 3:
        errors.append("compose: %d binpickd services, want 3" % len(replicas))
    lines = re.findall(r"(?m)^\s*server (\S+) (\S+):(\d+)", haproxy_cfg)
    servers = {name: host for name, host, _ in lines}
    ports = {name: int(port) for name, _, port in lines}
    for name, s in replicas.items():
        env = s.get("environment", {})
        check_env("compose " + name, env, known, errors)
        if not str(env.get("BINPICK_DB", "")).startswith("postgresql://"):
            errors.append("compose %s: BINPICK_DB is not a postgresql:// URL" % name)
        if name not in servers:
            errors.append("compose %s: no HAProxy server line for it" % name)
        elif servers[name] != name:
            errors.append("compose %s: HAProxy sends to host %s, not to the service" % (name, servers[name]))
        elif ports[name] != listen_port(env):
            errors.append("compose %s: HAProxy sends to port %d, binpickd listens on %d" %
                          (name, ports[name], listen_port(env)))
        grace = float(env.get("BINPICK_DRAIN_GRACE_S", 10))
        stop = float(str(s.get("stop_grace_period", "10s")).rstrip("s"))
        if stop <= grace:
            errors.append("compose %s: stop_grace_period %gs is not longer than the drain grace %gs" %
                          (name, stop, grace))
        if s.get("depends_on", {}).get("postgres", {}).get("condition") != "service_healthy":
            errors.append("compose %s: does not wait for a healthy postgres" % name)
    for name in servers:
        if name not in services:
            errors.append("haproxy.cfg: server %s is not a compose service" % name)
    if "postgres" not in services or "healthcheck" not in services.get("postgres", {}):
        errors.append("compose: no postgres service with a healthcheck")
    haproxy = services.get("haproxy", {})
    if not any(str(v).startswith("./haproxy.cfg:") for v in haproxy.get("volumes", [])):
        errors.append("compose haproxy: does not mount ./haproxy.cfg")
    if not str(haproxy.get("image", "")).startswith("haproxy:2.6"):
        errors.append("compose haproxy: image is not haproxy:2.6")


def matches(selector, labels):
    return bool(selector) and all(labels.get(k) == v for k, v in selector.items())


def env_map(container):
    return {e["name"]: e for e in container.get("env", [])}


def check_deployment(d, secrets, known, errors):
    labels = d["spec"]["template"]["metadata"]["labels"]
    if not matches(d["spec"]["selector"]["matchLabels"], labels):
        errors.append("Deployment %s: selector does not match its pod labels" % d["metadata"]["name"])
    pod = d["spec"]["template"]["spec"]
    c = pod["containers"][0]
    env = env_map(c)
    check_env("Deployment", env, known, errors)
    port = listen_port({"BINPICK_LISTEN": env["BINPICK_LISTEN"]["value"]})
    named = {p.get("name"): p["containerPort"] for p in c.get("ports", [])}
    if named.get("grpc") != port:
        errors.append("Deployment: containerPort grpc %s is not BINPICK_LISTEN's port %d" % (named.get("grpc"), port))
    for probe in ("readinessProbe", "livenessProbe"):
        grpc = c.get(probe, {}).get("grpc")
        if grpc is None:
            errors.append("Deployment: %s is not a native gRPC probe" % probe)
        elif grpc.get("port") != port:
            errors.append("Deployment: %s probes port %s, binpickd listens on %d" % (probe, grpc.get("port"), port))
    if c.get("livenessProbe", {}).get("grpc", {}).get("service") != "liveness":
        errors.append("Deployment: livenessProbe must ask for service \"liveness\" (a database outage would restart "
                      "every pod)")
    if c.get("readinessProbe", {}).get("grpc", {}).get("service", "") != "":
        errors.append("Deployment: readinessProbe must ask for the empty service name (database + drain)")
    grace = float(env.get("BINPICK_DRAIN_GRACE_S", {}).get("value", 10))
    if pod.get("terminationGracePeriodSeconds", 30) <= grace:
        errors.append("Deployment: terminationGracePeriodSeconds is not longer than the drain grace %g s" % grace)
    for e in env.values():
        ref = e.get("valueFrom", {}).get("secretKeyRef")
        if ref and ref["key"] not in secrets.get(ref["name"], {}):
            errors.append("Deployment: env %s uses Secret %s key %s, which is not there" %
                          (e["name"], ref["name"], ref["key"]))
    if "BINPICK_ADMIN_TOKEN" in env and "valueFrom" not in env["BINPICK_ADMIN_TOKEN"]:
        errors.append("Deployment: BINPICK_ADMIN_TOKEN must come from a Secret")
    return labels, named


def check_kubernetes(docs, known, errors):
    by_kind = {}
    for d in docs:
        by_kind.setdefault(d["kind"], []).append(d)
    for kind in ("Deployment", "Service", "PodDisruptionBudget", "Secret", "StatefulSet"):
        if kind not in by_kind:
            errors.append("kubernetes: no %s" % kind)
    if errors:
        return
    secrets = {s["metadata"]["name"]: s.get("stringData", s.get("data", {})) for s in by_kind["Secret"]}
    deployment = next(d for d in by_kind["Deployment"] if d["metadata"]["name"] == "binpickd")
    labels, named = check_deployment(deployment, secrets, known, errors)
    services = [s for s in by_kind["Service"] if matches(s["spec"].get("selector"), labels)]
    if not services or services[0]["spec"].get("clusterIP") != "None":
        errors.append("kubernetes: no headless Service (clusterIP: None) selecting the binpickd pods")
    for s in services:
        for p in s["spec"]["ports"]:
            target = p.get("targetPort", p["port"])
            if named.get(target, target) != named.get("grpc"):
                errors.append("Service %s: targetPort %s is not the grpc port" % (s["metadata"]["name"], target))
    if not any(matches(p["spec"]["selector"]["matchLabels"], labels) for p in by_kind["PodDisruptionBudget"]):
        errors.append("kubernetes: no PodDisruptionBudget selecting the binpickd pods")
    for st in by_kind["StatefulSet"]:
        if not matches(st["spec"]["selector"]["matchLabels"], st["spec"]["template"]["metadata"]["labels"]):
            errors.append("StatefulSet %s: selector does not match its pod labels" % st["metadata"]["name"])


def load_all(source):
    compose = yaml.safe_load(open(os.path.join(source, "docker", "compose.ha.yaml")))
    haproxy_cfg = open(os.path.join(source, "docker", "haproxy.cfg")).read()
    kube = os.path.join(source, "deploy", "kubernetes")
    listed = yaml.safe_load(open(os.path.join(kube, "kustomization.yaml")))["resources"]
    docs = []
    for name in listed:
        docs += [d for d in yaml.safe_load_all(open(os.path.join(kube, name))) if d]
    return compose, haproxy_cfg, docs


def check(compose, haproxy_cfg, docs, known):
    errors = []
    check_compose(compose, haproxy_cfg, known, errors)
    check_kubernetes(docs, known, errors)
    return errors


def external_checks(source, errors):
    """haproxy -c and docker compose config, where installed."""
    if shutil.which("haproxy"):
        out = subprocess.run(["haproxy", "-c", "-f", os.path.join(source, "docker", "haproxy.cfg")],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if out.returncode != 0:
            errors.append("haproxy -c docker/haproxy.cfg: " + out.stdout)
    else:
        print("deploy_files_test: haproxy not installed, haproxy -c skipped")
    docker = shutil.which("docker")
    has_compose = docker and subprocess.run([docker, "compose", "version"], stdout=subprocess.DEVNULL,
                                            stderr=subprocess.DEVNULL).returncode == 0
    if has_compose:
        env = dict(os.environ, BINPICK_ADMIN_TOKEN="x", BINPICK_PG_PASSWORD="y")
        out = subprocess.run([docker, "compose", "-f", os.path.join(source, "docker", "compose.ha.yaml"), "config",
                              "-q"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
        if out.returncode != 0:
            errors.append("docker compose config: " + out.stdout)
    else:
        print("deploy_files_test: docker compose not installed, the compose file is checked by this script only")


def self_test(compose, haproxy_cfg, docs, known):
    """Each planted fault must be reported."""
    def deployment(ds):
        return next(d for d in ds if d["kind"] == "Deployment")

    def container(ds):
        return deployment(ds)["spec"]["template"]["spec"]["containers"][0]

    faults = {
        "an unknown variable": lambda c, h, d: c["services"]["binpickd-1"]["environment"].update(BINPICK_NOPE="1"),
        "HAProxy on another port": lambda c, h, d: h.replace("binpickd-2:50051", "binpickd-2:50052"),
        "an HTTP readiness probe": lambda c, h, d: container(d).update(readinessProbe={"httpGet": {"port": 50051}}),
        "a liveness probe on the database": lambda c, h, d: container(d)["livenessProbe"]["grpc"].pop("service"),
        "a selector that misses the pods": lambda c, h, d: deployment(d)["spec"]["selector"]["matchLabels"].update(
            {"app.kubernetes.io/name": "other"}),
        "a missing Secret key": lambda c, h, d: next(x for x in d if x["kind"] == "Secret")["stringData"].pop(
            "admin-token"),
        "a short termination grace": lambda c, h, d: deployment(d)["spec"]["template"]["spec"].update(
            terminationGracePeriodSeconds=5),
    }
    missed = []
    for name, plant in faults.items():
        c, h, d = copy.deepcopy(compose), haproxy_cfg, copy.deepcopy(docs)
        changed = plant(c, h, d)
        if isinstance(changed, str):
            h = changed
        if not check(c, h, d, known):
            missed.append(name)
    return missed


def main():
    known = binpickd_env_names()
    if "BINPICK_DRAIN_GRACE_S" not in known:
        print("deploy_files_test: binpickd --help does not list BINPICK_DRAIN_GRACE_S")
        return 1
    compose, haproxy_cfg, docs = load_all(SOURCE)
    if "--self-test" in sys.argv:
        missed = self_test(compose, haproxy_cfg, docs, known)
        for name in missed:
            print("deploy_files_test: planted fault not found: " + name)
        print("deploy_files_test: self-test %s" % ("passed" if not missed else "FAILED"))
        return 1 if missed else 0
    errors = check(compose, haproxy_cfg, docs, known)
    external_checks(SOURCE, errors)
    for e in errors:
        print("deploy_files_test: " + e)
    verdict = "consistent" if not errors else "%d errors" % len(errors)
    print("deploy_files_test: %d documents, %s" % (len(docs), verdict))
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
