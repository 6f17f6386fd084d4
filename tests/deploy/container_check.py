#!/usr/bin/python3
"""Checks the production image and the compose file without a Docker engine.

deploy/Dockerfile (read with tests/deploy/dockerfile.py):
  - at least two stages; the final one starts from a slim base, copies its
    executables from an earlier stage and never the whole repository, and
    installs no -dev package, compiler or build tool;
  - the build stage's TARGETS holds every binary of deploy/services.conf
    (through `deploy/iac-stack manifest`) and iac-tool;
  - the final stage runs as a user that is not root (its last USER), which
    owns the recordings volume's folder;
  - its HEALTHCHECK runs deploy/iac-healthcheck (installed in the image),
    which asks `iac-tool status --wait-for`;
  - it EXPOSEs the Foxglove bridge's 8765 and the dashboard's 8080.
deploy/docker-compose.yml, as `docker-compose config` resolves it: every
service on the image, with host networking and no port mapping, no
healthcheck disabled, no root user; the header names the two ports.

  tests/deploy/container_check.py [--root DIR]   the check (exit 1 naming each failure)
  tests/deploy/container_check.py --self-test    the old single-stage Dockerfile
      (tests/deploy/fixtures/Dockerfile.single-stage) and broken copies of the
      files must each fail

Needs Debian's python3-yaml and docker-compose (deploy/debian-packages.txt).
"""

import argparse
import os
import re
import shutil
import subprocess
import sys

import dockerfile as df  # tests/deploy/dockerfile.py

try:
    import yaml
except ImportError:
    sys.exit("container_check: needs PyYAML (python3-yaml); run with /usr/bin/python3")

DOCKERFILE = "deploy/Dockerfile"
COMPOSE = "deploy/docker-compose.yml"
HEALTHCHECK = "deploy/iac-healthcheck"
PORTS = {8765: "the Foxglove bridge", 8080: "the dashboard"}
BUILD_TOOLS = re.compile(r"(^|[\s/])(\S+-dev|build-essential|g\+\+(-\d+)?|gcc(-\d+)?|clang(-\d+)?"
                         r"|cmake|ninja-build|debian-packages\.txt)(\s|$)")


def manifest_binaries(root):
    out = subprocess.run([os.path.join(root, "deploy", "iac-stack"), "manifest"],
                         check=True, capture_output=True, text=True).stdout
    return sorted({line.split()[1] for line in out.splitlines() if line.split()})


def targets_of(stage):
    """The words of the stage's ARG TARGETS default."""
    for arg in stage.all("ARG"):
        name, _, value = arg.partition("=")
        if name.strip() == "TARGETS":
            return value.strip().strip('"').split()
    return []


def check_stages(st, binaries):
    errors = []
    final, builds = st[-1], st[:-1]
    if not re.search(r"(^|[:/-])slim($|[-:@])|distroless", final.base):
        errors.append(f"the runtime stage starts from {final.base}, not a slim base "
                      "(debian:bookworm-slim)")
    for text in final.all("COPY") + final.all("ADD"):
        flags, sources, _ = df.copy_args(text)
        if "from" not in flags and any(os.path.normpath(s) == "." for s in sources):
            errors.append(f"the runtime stage copies the whole repository (COPY {text})")
    for text in final.all("RUN"):
        m = BUILD_TOOLS.search(text)
        if m:
            errors.append(f"the runtime stage installs build-time packages ({m.group(2)}): RUN {text[:80]}")
    names = {s.name for s in builds if s.name} | {str(i) for i in range(len(builds))}
    froms = [df.copy_args(t)[0].get("from") for t in final.all("COPY")]
    if not any(f in names for f in froms):
        errors.append("the runtime stage copies nothing from the build stage (COPY --from=build)")
    targets = [t for s in builds for t in targets_of(s)]
    for b in sorted(set(binaries) | {"iac-tool"}):
        if b not in targets:
            errors.append(f"the build stage's TARGETS has no {b}, which the image must run "
                          f"({'the HEALTHCHECK' if b == 'iac-tool' else 'deploy/services.conf'})")
    return errors


def check_user(final):
    user = final.last("USER")
    if user is None:
        return ["the runtime stage has no USER: its services run as root"]
    name = user.split(":")[0].strip()
    if name in ("root", "0", ""):
        return [f"the runtime stage runs as root (USER {user})"]
    runs = " ".join(final.all("RUN"))
    errors = []
    if not name.isdigit() and not re.search(rf"useradd\b[^;&]*\s{re.escape(name)}(\s|$)", runs):
        errors.append(f"the runtime stage runs as {name}, whom no RUN creates (useradd)")
    for volume in final.all("VOLUME"):
        for folder in re.findall(r"/[\w./-]+", volume):
            if not re.search(rf"chown\s+\S*{re.escape(name)}\S*\s+[^;&]*{re.escape(folder)}", runs):
                errors.append(f"the volume {folder} is not made {name}'s (chown in a RUN): "
                              "the non-root user could not write it")
    return errors


def check_healthcheck(st, script):
    final = st[-1]
    hc = final.last("HEALTHCHECK")
    if hc is None:
        return ["the runtime stage has no HEALTHCHECK"]
    if re.match(r"\s*NONE\b", hc, re.I):
        return ["the runtime stage's HEALTHCHECK is NONE"]
    m = re.search(r"\bCMD\s+(.*)$", hc)
    if not m:
        return [f"HEALTHCHECK without CMD: {hc}"]
    cmd = m.group(1)
    if "iac-tool" in cmd and "status" in cmd:
        return []
    if "iac-healthcheck" not in cmd:
        return [f"the HEALTHCHECK runs neither iac-tool status nor iac-healthcheck: {cmd}"]
    errors = []
    if not re.search(r"\"\$TOOL\"[^\n]*\bstatus\b[^\n]*--wait-for|iac-tool\s+status", script) or \
            "TOOL=${IAC_TOOL:-iac-tool}" not in script:
        errors.append(f"{HEALTHCHECK} does not ask iac-tool status --wait-for")
    builds = " ".join(" ".join(s.all("RUN")) for s in st[:-1])
    if not re.search(r"install\b[^;&]*deploy/iac-healthcheck", builds) and \
            "deploy/iac-healthcheck" not in " ".join(final.all("COPY")):
        errors.append("the image does not install deploy/iac-healthcheck, which its HEALTHCHECK runs")
    return errors


def check_dockerfile(text, binaries, script):
    """The errors of the Dockerfile `text` (empty: it passes)."""
    st = df.stages(text)
    if len(st) < 2:
        return [f"{DOCKERFILE} has {len(st)} stage(s): it needs a build stage and a runtime stage"] + \
            (check_user(st[-1]) + check_healthcheck(st, script) if st else [])
    final = st[-1]
    errors = check_stages(st, binaries) + check_user(final) + check_healthcheck(st, script)
    exposed = {int(p.split("/")[0]) for e in final.all("EXPOSE") for p in e.split()}
    for port, what in PORTS.items():
        if port not in exposed:
            errors.append(f"the runtime stage does not EXPOSE {port} ({what})")
    return errors


def check_compose(config, raw):
    errors = []
    for name, s in (config.get("services") or {}).items():
        if s.get("network_mode") != "host":
            errors.append(f"{name}: network_mode {s.get('network_mode')!r}, not host")
        if s.get("ports"):
            errors.append(f"{name}: ports {s['ports']}: with host networking nothing is mapped")
        if s.get("image") != "iac:latest" or (s.get("build") or {}).get("dockerfile") != DOCKERFILE:
            errors.append(f"{name}: not the image iac:latest built from {DOCKERFILE}")
        if (s.get("healthcheck") or {}).get("disable"):
            errors.append(f"{name}: its healthcheck is disabled")
        if str(s.get("user", "")).split(":")[0] in ("root", "0"):
            errors.append(f"{name}: runs as root (user: {s['user']})")
    header = "".join(line for line in raw.splitlines(True) if line.startswith("#"))
    for port, what in PORTS.items():
        if str(port) not in header:
            errors.append(f"{COMPOSE}'s header does not say where {what} listens ({port})")
    return errors


def compose_config(path):
    """`docker-compose config` of the file, parsed; (None, error) when it refuses."""
    exe = shutil.which("docker-compose")
    if not exe:
        return None, "docker-compose is not installed (deploy/debian-packages.txt)"
    r = subprocess.run([exe, "-f", path, "config"], capture_output=True, text=True)
    if r.returncode:
        return None, f"docker-compose config refuses {path}: {r.stderr.strip()}"
    return yaml.safe_load(r.stdout), None


def read(root, rel):
    with open(os.path.join(root, rel)) as f:
        return f.read()


def main_check(root):
    binaries = manifest_binaries(root)
    errors = check_dockerfile(read(root, DOCKERFILE), binaries, read(root, HEALTHCHECK))
    config, err = compose_config(os.path.join(root, COMPOSE))
    errors += [err] if err else check_compose(config, read(root, COMPOSE))
    for e in errors:
        print(f"FAIL: {e}")
    if not errors:
        print(f"ok: {DOCKERFILE} builds in a stage of its own and runs {len(binaries)} binaries "
              f"as a non-root user with a HEALTHCHECK; {COMPOSE} passes docker-compose config "
              f"({len(config['services'])} services, host networking)")
    return 1 if errors else 0


def self_test(root, tmp):
    binaries = manifest_binaries(root)
    text, script = read(root, DOCKERFILE), read(root, HEALTHCHECK)
    if check_dockerfile(text, binaries, script):
        print("FAIL: the real Dockerfile does not pass, so the self-test means nothing")
        return 1
    old = read(root, "tests/deploy/fixtures/Dockerfile.single-stage")
    variants = {
        "the old single-stage Dockerfile": old,
        "USER root": text.replace("USER iac", "USER root"),
        "no USER": text.replace("USER iac\n", ""),
        "no HEALTHCHECK": re.sub(r"HEALTHCHECK[^\n]*\\\n[^\n]*\n", "", text),
        "HEALTHCHECK NONE": re.sub(r"HEALTHCHECK[^\n]*\\\n[^\n]*\n", "HEALTHCHECK NONE\n", text),
        "a full runtime base": text.replace("FROM debian:bookworm-slim", "FROM debian:bookworm"),
        "a -dev package in the runtime stage": text.replace(
            "xargs apt-get install -y --no-install-recommends < /tmp/runtime",
            "xargs apt-get install -y --no-install-recommends libspdlog-dev < /tmp/runtime"),
        "no iac-tool built": text.replace(" iac-tool ", " "),
        "the recordings folder left to root": text.replace(" && chown iac:iac /recordings", ""),
        "the ports not exposed": text.replace("EXPOSE 8765 8080", "EXPOSE 8765"),
    }
    failed = 0
    for what, variant in variants.items():
        errs = check_dockerfile(variant, binaries, script)
        print(f"{'caught' if errs else 'MISSED'}: {what}" + (f" ({'; '.join(errs)})" if errs else ""))
        failed += not errs
    errs = check_dockerfile(text, binaries + ["iac-not-built"], script)
    print(f"{'caught' if errs else 'MISSED'}: a service of services.conf not built"
          + (f" ({errs[0]})" if errs else ""))
    failed += not errs
    compose = read(root, COMPOSE)
    broken = compose.replace("  network_mode: host\n", "  ports: [\"8765:8765\"]\n", 1)
    path = os.path.join(tmp, "docker-compose.yml")
    with open(path, "w") as f:
        f.write(broken.replace("context: ..", f"context: {root}"))
    config, err = compose_config(path)
    errs = [err] if err else check_compose(config, broken)
    print(f"{'caught' if errs else 'MISSED'}: bridge networking with a port mapping"
          + (f" ({errs[0]})" if errs else ""))
    failed += not errs
    if failed:
        print(f"FAIL: {failed} broken variant(s) went unnoticed")
        return 1
    print("ok: every broken variant was caught")
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                   "..", ".."))
    ap.add_argument("--self-test", action="store_true")
    a = ap.parse_args()
    root = os.path.abspath(a.root)
    if a.self_test:
        import tempfile
        with tempfile.TemporaryDirectory() as tmp:
            return self_test(root, tmp)
    return main_check(root)


if __name__ == "__main__":
    sys.exit(main())
