#!/usr/bin/python3
"""Checks that deploy/docker-compose.yml runs the stack that deploy/iac-stack runs.

The launcher's services and flags come from deploy/services.conf, read here
through the launcher itself (`deploy/iac-stack manifest`), so that what is
compared is what the launcher starts. For every service the compose file must
have the same name, the same binary and the same arguments, where a manifest
placeholder @X@ is written ${IAC_X:-default} (or ${IAC_X}) in the compose file,
except @DDS_CONFIG@, which must be the literal path of the loopback Cyclone
XML that CYCLONEDDS_URI names. It also checks what keeps DDS on loopback and
the recordings in a volume: host networking, CYCLONEDDS_URI pointing at the
image's copy of deploy/cyclonedds-loopback.xml, the recorder's --out folder on
a named volume, and the start order (each service depends on the previous
one of the manifest). When they differ it prints a diff and exits 1.

  tests/deploy/compose_matches_launcher.py [--root DIR]   the check
  tests/deploy/compose_matches_launcher.py --self-test    breaks copies of the
      files in several ways and checks that each is caught

Needs Debian's python3-yaml (deploy/debian-packages.txt), hence /usr/bin/python3.
If docker-compose is installed, `docker-compose config -q` must accept the file too.
"""

import argparse
import copy
import difflib
import os
import re
import shutil
import subprocess
import sys
import tempfile

import dockerfile as dockerfile_parser  # tests/deploy/dockerfile.py

try:
    import yaml
except ImportError:
    sys.exit("compose_matches_launcher: needs PyYAML: apt-get install python3-yaml "
             "(listed in deploy/debian-packages.txt), and run with /usr/bin/python3")

COMPOSE = "deploy/docker-compose.yml"
DOCKERFILE = "deploy/Dockerfile"
LOOPBACK_XML = "deploy/cyclonedds-loopback.xml"
VAR = re.compile(r"\$\{IAC_([A-Z][A-Z0-9_]*)(?::?-([^}]*))?\}")


def read_manifest(root, manifest_file=None):
    """[(name, binary, [args])] in start order, as the launcher parses it."""
    env = dict(os.environ)
    if manifest_file:
        env["IAC_STACK_MANIFEST"] = manifest_file
    out = subprocess.run([os.path.join(root, "deploy", "iac-stack"), "manifest"], env=env,
                         check=True, capture_output=True, text=True).stdout
    services = []
    for line in out.splitlines():
        words = line.split()
        if words:
            services.append((words[0], words[1], words[2:]))
    return services


def env_of(service):
    env = service.get("environment") or {}
    if isinstance(env, list):
        env = dict(e.split("=", 1) if "=" in e else (e, None) for e in env)
    return env


def list_of(value):
    if value is None:
        return []
    if isinstance(value, dict):
        return list(value)
    return list(value)


def image_xml(dockerfile_text):
    """Where the image (the Dockerfile's final stage) holds its copy of the loopback XML."""
    return dockerfile_parser.context_file_in_final_stage(dockerfile_text, LOOPBACK_XML)


def normalize(arg, dds_path, where, errors):
    """The compose argument written as the manifest would write it."""
    if arg == dds_path:
        return "@DDS_CONFIG@"

    def placeholder(m):
        if m.group(1) == "DDS_CONFIG":
            errors.append(f"{where}: the DDS config must be the literal {dds_path}, "
                          f"not a variable ({m.group(0)}): DDS stays on loopback")
        return f"@{m.group(1)}@"

    out = VAR.sub(placeholder, str(arg))
    if "$" in out:
        errors.append(f"{where}: '{arg}' uses a variable that is not ${{IAC_NAME:-default}}")
    return out


def arg_diff(ours, theirs):
    """What differs between two argument lists, in words."""
    out = []
    sm = difflib.SequenceMatcher(a=ours, b=theirs, autojunk=False)
    for op, i1, i2, j1, j2 in sm.get_opcodes():
        if op == "equal":
            continue
        a, b = " ".join(ours[i1:i2]), " ".join(theirs[j1:j2])
        if op == "delete":
            out.append(f"launcher only: {a}")
        elif op == "insert":
            out.append(f"compose only: {b}")
        else:
            out.append(f"launcher {a}  <->  compose {b}")
    return out


def check(compose, manifest, dockerfile_text):
    """Returns (errors, diff lines)."""
    errors, diff = [], []
    services = compose.get("services") or {}
    if not isinstance(services, dict):
        return ["the compose file has no services mapping"], diff

    # Which file CYCLONEDDS_URI names, and that it is the image's copy of the XML.
    uris = {name: env_of(s).get("CYCLONEDDS_URI") for name, s in services.items()}
    for name, uri in uris.items():
        if not uri:
            errors.append(f"{name}: no CYCLONEDDS_URI in its environment")
    given = sorted({u for u in uris.values() if u})
    dds_path = None
    if len(given) > 1:
        errors.append(f"the services' CYCLONEDDS_URI differ: {given}")
    elif given:
        if not given[0].startswith("file:///"):
            errors.append(f"CYCLONEDDS_URI must be file:///<path>, got {given[0]}")
        else:
            dds_path = given[0][len("file://"):]
            want = image_xml(dockerfile_text)
            if dds_path != want:
                errors.append(f"CYCLONEDDS_URI names {dds_path}, but the image's copy of "
                              f"{LOOPBACK_XML} is {want} ({DOCKERFILE}, its final stage)")

    # The services and their command lines.
    names = [m[0] for m in manifest]
    left = [f"{n}: {b} {' '.join(a)}" for n, b, a in manifest]
    right = []
    for name in names + sorted(set(services) - set(names)):
        if name not in services:
            continue
        cmd = services[name].get("command")
        if isinstance(cmd, str):
            errors.append(f"{name}: write command as a list, one argument an item")
            cmd = cmd.split()
        cmd = [normalize(a, dds_path, name, errors) for a in (cmd or [])]
        right.append(f"{name}: {' '.join(cmd)}")
    if left != right:
        errors.append("the services or their flags differ between the launcher's manifest "
                      "(deploy/services.conf) and the compose file")
        diff = list(difflib.unified_diff(left, right, "launcher (deploy/iac-stack manifest)",
                                         COMPOSE, lineterm="", n=0))
        for name, binary, args in manifest:
            if name in services:
                theirs = [normalize(a, dds_path, name, []) for a in services[name].get("command") or []]
                diff += [f"  {name}: {d}" for d in arg_diff([binary] + args, theirs)]
            else:
                diff.append(f"  {name}: in the launcher, not in the compose file")
        diff += [f"  {n}: in the compose file, not in the launcher" for n in services if n not in names]

    declared_volumes = set((compose.get("volumes") or {}).keys())
    for i, name in enumerate(names):
        s = services.get(name)
        if s is None:
            continue
        if s.get("network_mode") != "host":
            errors.append(f"{name}: network_mode must be host (got {s.get('network_mode')!r})")
        for key in ("ports", "networks"):
            if key in s:
                errors.append(f"{name}: no '{key}' with host networking")
        want = [names[i - 1]] if i else []
        if sorted(list_of(s.get("depends_on"))) != want:
            errors.append(f"{name}: depends_on {list_of(s.get('depends_on'))}, but the launcher "
                          f"starts it {'after ' + want[0] if want else 'first'}")
        # The folder given to --out must be a named volume's mount point.
        cmd = s.get("command") or []
        for j, a in enumerate(cmd[:-1]):
            if a != "--out":
                continue
            m = VAR.match(str(cmd[j + 1]))
            folder = m.group(2) if m and m.group(1) == "OUT" else None
            if not folder:
                errors.append(f"{name}: --out must start with ${{IAC_OUT:-/folder}}")
                continue
            mounts = {}
            for v in s.get("volumes") or []:
                parts = v.split(":") if isinstance(v, str) else [v.get("source"), v.get("target")]
                if len(parts) >= 2:
                    mounts[parts[1]] = parts[0]
            if mounts.get(folder) not in declared_volumes:
                errors.append(f"{name}: writes to {folder}, which is not a named volume "
                              f"(mounts {mounts}, volumes {sorted(declared_volumes)})")
    return errors, diff


def load(root, manifest_file=None):
    with open(os.path.join(root, COMPOSE)) as f:
        compose = yaml.safe_load(f)
    with open(os.path.join(root, DOCKERFILE)) as f:
        dockerfile = f.read()
    return compose, read_manifest(root, manifest_file), dockerfile


def report(errors, diff):
    for e in errors:
        print(f"FAIL: {e}")
    if diff:
        print("\n".join(diff))


def main_check(root):
    compose, manifest, dockerfile = load(root)
    errors, diff = check(compose, manifest, dockerfile)
    if shutil.which("docker-compose"):
        r = subprocess.run(["docker-compose", "-f", os.path.join(root, COMPOSE), "config", "-q"],
                           capture_output=True, text=True)
        if r.returncode:
            errors.append("docker-compose config refuses the file: " + r.stderr.strip())
    if errors:
        report(errors, diff)
        return 1
    print(f"ok: {len(manifest)} services ({', '.join(m[0] for m in manifest)}) with the same "
          f"flags in the launcher and {COMPOSE}")
    return 0


def self_test(root):
    """Each mutation of the compose file, the manifest or the Dockerfile must be caught."""
    compose, manifest, dockerfile = load(root)
    errors, diff = check(compose, manifest, dockerfile)
    if errors:
        report(errors, diff)
        print("FAIL: the real files do not pass, so the self-test means nothing")
        return 1
    names = [m[0] for m in manifest]
    last, mid = names[-1], names[len(names) // 2]

    def services(c):
        return c["services"]

    mutations = {
        "a flag dropped from a compose command":
            lambda c, m, d: services(c)[mid]["command"].pop(),
        "a flag value changed":
            lambda c, m, d: services(c)[last]["command"].__setitem__(2, "/config/other.json"),
        "a variable turned into a literal":
            lambda c, m, d: services(c)[last]["command"].__setitem__(
                services(c)[last]["command"].index("--domain") + 1, "0"),
        "a compose service renamed":
            lambda c, m, d: services(c).__setitem__(mid + "_x", services(c).pop(mid)),
        "a service missing from the compose file":
            lambda c, m, d: services(c).pop(names[0]) and
            services(c)[names[1]].pop("depends_on", None),
        "bridge networking":
            lambda c, m, d: services(c)[last].__setitem__("network_mode", "bridge"),
        "CYCLONEDDS_URI elsewhere":
            lambda c, m, d: services(c)[names[0]]["environment"].__setitem__(
                "CYCLONEDDS_URI", "file:///etc/cyclonedds.xml"),
        "the DDS config as a variable":
            lambda c, m, d: services(c)[mid]["command"].__setitem__(
                services(c)[mid]["command"].index("--dds-config") + 1,
                "${IAC_DDS_CONFIG:-/opt/iac/deploy/cyclonedds-loopback.xml}"),
        "the start order changed":
            lambda c, m, d: services(c)[last].__setitem__("depends_on", [names[0]]),
        "the recordings volume not mounted":
            lambda c, m, d: services(c)["recorder"].__setitem__("volumes", []),
        "a flag added to the manifest":
            lambda c, m, d: m[names.index(mid)][2].extend(["--linger", "2"]),
        "a service added to the manifest":
            lambda c, m, d: m.append(("monitor", "iac-monitor", ["--domain", "@DOMAIN@"])),
    }
    failed = 0
    for what, mutate in mutations.items():
        c, m = copy.deepcopy(compose), copy.deepcopy(manifest)
        mutate(c, m, dockerfile)
        errs, _ = check(c, m, dockerfile)
        print(f"{'caught' if errs else 'MISSED'}: {what}" + (f" ({errs[0]})" if errs else ""))
        failed += not errs
    # The image no longer holds the XML where CYCLONEDDS_URI points.
    moved = dockerfile.replace(f"{LOOPBACK_XML} /opt/iac/{LOOPBACK_XML}", f"{LOOPBACK_XML} /srv/iac/")
    errs, _ = check(compose, manifest, moved)
    print(f"{'caught' if errs else 'MISSED'}: the loopback XML copied elsewhere in the image"
          + (f" ({errs[0]})" if errs else ""))
    failed += not errs
    # Through the launcher itself: a manifest that lost a flag.
    with tempfile.TemporaryDirectory() as tmp:
        broken = os.path.join(tmp, "services.conf")
        with open(os.path.join(root, "deploy", "services.conf")) as f:
            text = f.read()
        with open(broken, "w") as f:
            f.write(text.replace(" --run-id @RUN_ID@", "", 1))
        errs, _ = check(compose, read_manifest(root, broken), dockerfile)
        print(f"{'caught' if errs else 'MISSED'}: a flag removed from deploy/services.conf")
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
    return self_test(root) if a.self_test else main_check(root)


if __name__ == "__main__":
    sys.exit(main())
