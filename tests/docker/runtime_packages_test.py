#!/usr/bin/env python3
"""ctest RuntimePackagesCoverBinpickdLibraries: every shared library binpickd and binpick load directly (DT_NEEDED)
comes from a package in docker/install-deps.sh's RUNTIME_PKGS or from one of their dependencies (apt-cache), so
the Docker image's runtime stage (install-deps.sh --runtime) can start them. Found by running the image:
libpcl_segmentation.so.1.13 was missing.
  runtime_packages_test.py SOURCE_DIR BINARY...
"""
import re
import subprocess
import sys


def runtime_packages(source_dir):
    text = open(source_dir + '/docker/install-deps.sh', encoding='utf-8').read()
    block = re.search(r'^RUNTIME_PKGS=\((.*?)^\)', text, re.M | re.S).group(1)
    return block.split()


def needed_libraries(binary):
    out = subprocess.run(['readelf', '-d', binary], check=True, capture_output=True, text=True).stdout
    return re.findall(r'\(NEEDED\)\s+Shared library: \[([^\]]+)\]', out)


def owning_packages(libraries):
    """{library: package} for the x86-64 copies (one dpkg -S call for all of them)."""
    patterns = ['*/x86_64-linux-gnu/' + lib for lib in libraries]
    out = subprocess.run(['dpkg', '-S'] + patterns, capture_output=True, text=True).stdout
    owners = {}
    for line in out.splitlines():
        package, _, path = line.partition(': ')
        library = path.rsplit('/', 1)[-1]
        if library in libraries and library not in owners:
            owners[library] = package.split(',')[0].split(':')[0].strip()
    return owners


def dependency_closure(packages):
    out = subprocess.run(['apt-cache', 'depends', '--recurse', '--no-recommends', '--no-suggests', '--no-conflicts',
                          '--no-breaks', '--no-replaces', '--no-enhances', '--no-pre-depends'] + packages,
                         check=True, capture_output=True, text=True).stdout
    closure = set(packages)
    for line in out.splitlines():
        m = re.match(r'^\s*(?:\|)?Depends: <?([^\s>]+)>?', line)
        if m:
            closure.add(m.group(1).split(':')[0])
        elif line and not line.startswith(' '):
            closure.add(line.strip().split(':')[0])
    return closure


def main(argv):
    source_dir, binaries = argv[1], argv[2:]
    closure = dependency_closure(runtime_packages(source_dir))
    missing = []
    needed = {binary: needed_libraries(binary) for binary in binaries}
    owners = owning_packages(sorted({lib for libs in needed.values() for lib in libs}))
    for binary, libraries in needed.items():
        for library in libraries:
            package = owners.get(library)
            if package is None:
                missing.append('%s: %s belongs to no installed package' % (binary, library))
            elif package not in closure:
                missing.append('%s needs %s from %s, which RUNTIME_PKGS does not pull in' % (binary, library, package))
    for m in missing:
        print('error:', m)
    print('%d binaries checked against %d runtime packages (closure %d): %d missing' %
          (len(binaries), len(runtime_packages(source_dir)), len(closure), len(missing)))
    return 1 if missing else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
