#!/usr/bin/env python3
"""The layering of DESIGN.md, checked over the include graph of the C++ sources.

  engine/** (the core and engine/sim/) never includes server/, clients/, the protos (binpick/v1/..., *.pb.h),
            SQLite or gRPC;
  engine/** outside engine/sim/ never includes engine/sim/ (simulation is for tests, tools and simulated cells);
  server/** never includes engine/sim/, and no CMakeLists.txt under server/ links binpick_sim;
  clients/** never includes server/.

Usage: include_layering_test.py SOURCE_ROOT   prints one line per violation (path:line: rule: the include line)
                                              and exits 1 when there is any, 0 otherwise.
       include_layering_test.py --self-test   plants one violation of each rule in a temporary tree and fails
                                              unless every one is reported with its file and line.
"""

import os
import re
import sys
import tempfile

CXX_EXTENSIONS = (".h", ".hh", ".hpp", ".cc", ".cpp", ".cxx", ".c", ".inc")
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]')

# (rule name, folder the rule applies to, folders exempt from it, predicate over the included path)
FORBIDDEN_ANYWHERE_IN_ENGINE = re.compile(r"^(server/|clients/|binpick/v1/|grpc|grpcpp/|sqlite3)|\.pb\.h$")
RULES = [
    ("engine must not include server, clients, protos, SQLite or gRPC", "engine/", (),
     lambda inc: FORBIDDEN_ANYWHERE_IN_ENGINE.search(inc) is not None),
    ("the engine core must not include engine/sim", "engine/", ("engine/sim/",),
     lambda inc: inc.startswith("engine/sim/")),
    ("server must not include engine/sim", "server/", (),
     lambda inc: inc.startswith("engine/sim/")),
    ("clients must not include server", "clients/", (),
     lambda inc: inc.startswith("server/")),
]
REQUIRED_FOLDERS = ("engine", "server", "clients")


def source_files(root, folder):
    for directory, _, names in os.walk(os.path.join(root, folder)):
        for name in sorted(names):
            if name.endswith(CXX_EXTENSIONS):
                yield os.path.relpath(os.path.join(directory, name), root).replace(os.sep, "/")


def violations(root):
    """Returns (violation lines, number of files read)."""
    found, files_read = [], 0
    for folder in REQUIRED_FOLDERS:
        if not os.path.isdir(os.path.join(root, folder)):
            found.append(f"{folder}/: missing below {root}: not a binpick source tree")
    for folder in REQUIRED_FOLDERS:
        for path in source_files(root, folder):
            files_read += 1
            with open(os.path.join(root, path), encoding="utf-8", errors="replace") as f:
                for line_number, line in enumerate(f, start=1):
                    match = INCLUDE.match(line)
                    if not match:
                        continue
                    included = match.group(1)
                    for rule, applies_to, exempt, forbidden in RULES:
                        if (path.startswith(applies_to) and not path.startswith(exempt) and forbidden(included)):
                            found.append(f"{path}:{line_number}: {rule}: {line.strip()}")
    for path in source_cmake_files(root, "server"):
        with open(os.path.join(root, path), encoding="utf-8", errors="replace") as f:
            for line_number, line in enumerate(f, start=1):
                if re.search(r"\bbinpick_sim\b", line.split("#", 1)[0]):
                    found.append(f"{path}:{line_number}: server must not link binpick_sim: {line.strip()}")
    return found, files_read


def source_cmake_files(root, folder):
    for directory, _, names in os.walk(os.path.join(root, folder)):
        if "CMakeLists.txt" in names:
            yield os.path.relpath(os.path.join(directory, "CMakeLists.txt"), root).replace(os.sep, "/")


def check(root):
    found, files_read = violations(root)
    for line in found:
        print(line)
    if files_read < 10:
        print(f"only {files_read} C++ files under {root}/{{engine,server,clients}}: wrong source root?")
        return 1
    print(f"{files_read} files read, {len(found)} layering violations")
    return 1 if found else 0


def self_test():
    planted = {
        "engine/cloud/bad_proto.cc": ('#include "binpick/v1/picks.pb.h"', 1),
        "engine/mesh/bad_server.h": ('#include <Eigen/Core>\n#include "server/pick_service.h"', 2),
        "engine/grasp/bad_sqlite.cc": ("\n\n#  include <sqlite3.h>", 3),
        "engine/grasp/bad_grpc.cc": ("#include <grpcpp/grpcpp.h>", 1),
        "engine/recognition3d/bad_sim.cc": ('#include "engine/sim/synthetic_bin.h"', 1),
        "engine/sim/bad_client.cc": ('#include "engine/sim/bin_drop.h"\n#include "clients/cell/cell_loop.h"', 2),
        "server/bad_sim.cc": ('#include "engine/mesh/bin_mesh.h"\n#include "engine/sim/bin_drop.h"', 2),
        "clients/cell/bad_server.cc": ('#include "server/store/store.h"', 1),
        "server/CMakeLists.txt": ("add_library(x a.cc)\ntarget_link_libraries(x binpick_engine binpick_sim)", 2),
    }
    allowed = {
        "engine/sim/fine.cc": '#include "engine/sim/bin_drop.h"\n#include "engine/mesh/embree_scene.h"',
        "server/fine.cc": '#include "engine/mesh/bin_mesh.h"\n#include "server/store/store.h"',
        "clients/cell/fine.cc": '#include "engine/sim/synthetic_bin.h"\n#include "clients/cpp/client.h"',
        "engine/cloud/fine.cc": "// #include \"server/pick_service.h\" is only a comment here",
    }
    with tempfile.TemporaryDirectory() as root:
        for path, text in list((p, t) for p, (t, _) in planted.items()) + list(allowed.items()):
            os.makedirs(os.path.dirname(os.path.join(root, path)), exist_ok=True)
            with open(os.path.join(root, path), "w", encoding="utf-8") as f:
                f.write(text + "\n")
        found, _ = violations(root)
    failures = []
    for path, (_, line_number) in planted.items():
        if not any(v.startswith(f"{path}:{line_number}: ") for v in found):
            failures.append(f"planted violation {path}:{line_number} not reported")
    if len(found) != len(planted):
        failures.append(f"{len(found)} reported for {len(planted)} planted: {found}")
    for line in failures:
        print(line)
    print("self-test " + ("failed" if failures else f"passed: {len(planted)} planted violations reported"))
    return 1 if failures else 0


if __name__ == "__main__":
    if len(sys.argv) == 2 and sys.argv[1] == "--self-test":
        sys.exit(self_test())
    if len(sys.argv) != 2:
        print(__doc__)
        sys.exit(2)
    sys.exit(check(sys.argv[1]))
