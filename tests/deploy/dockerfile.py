"""A Dockerfile read into its stages, for the checks of tests/deploy.

Only what the checks need: instructions with their continuation lines
joined and comments dropped, grouped by stage (one per FROM), and where the
final stage puts a file of the build context.
"""

import os
import re
import shlex


class Stage:
    """One FROM ... [AS name] and its instructions, [(KEYWORD, text)]."""

    def __init__(self, base, name, line):
        self.base, self.name, self.line = base, name, line
        self.instructions = []

    def all(self, keyword):
        return [text for k, text in self.instructions if k == keyword]

    def last(self, keyword):
        found = self.all(keyword)
        return found[-1] if found else None


def instructions(text):
    """[(line number, KEYWORD, text)]: continuation lines joined."""
    out, buf, start = [], "", 0
    for n, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not buf and (not line or line.startswith("#")):
            continue
        if buf and line.startswith("#"):
            continue  # a comment inside a continued instruction
        if not buf:
            start = n
        if line.endswith("\\"):
            buf += line[:-1] + " "
            continue
        buf += line
        keyword, _, rest = buf.partition(" ")
        out.append((start, keyword.upper(), rest.strip()))
        buf = ""
    return out


def stages(text):
    """The Dockerfile's stages, in order."""
    out = []
    for n, keyword, rest in instructions(text):
        if keyword == "FROM":
            words = [w for w in rest.split() if not w.startswith("--")]
            name = words[2] if len(words) >= 3 and words[1].upper() == "AS" else None
            out.append(Stage(words[0] if words else "", name, n))
        elif out:
            out[-1].instructions.append((keyword, rest))
    return out


def copy_args(text):
    """A COPY's (flags {name: value}, sources, destination); JSON form too."""
    words = shlex.split(text) if not text.startswith("[") else __import__("json").loads(text)
    flags = {}
    while words and words[0].startswith("--"):
        k, _, v = words.pop(0)[2:].partition("=")
        flags[k] = v
    return flags, words[:-1], words[-1] if words else ""


def context_file_in_final_stage(text, path):
    """Where the final stage holds the build context's file `path` (copied
    from the context itself, or with the whole context), else None."""
    all_stages = stages(text)
    if not all_stages:
        return None
    workdir, found = "/", None
    for keyword, rest in all_stages[-1].instructions:
        if keyword == "WORKDIR":
            workdir = os.path.join(workdir, rest)
        if keyword not in ("COPY", "ADD"):
            continue
        flags, sources, dest = copy_args(rest)
        if "from" in flags:
            continue
        dest = os.path.join(workdir, dest)
        for src in sources:
            src = os.path.normpath(src)
            if src == ".":
                found = os.path.join(dest, path)
            elif src == os.path.normpath(path):
                found = os.path.join(dest, os.path.basename(path)) if dest.endswith("/") else dest
            elif path.startswith(src + "/"):
                found = os.path.join(dest, os.path.relpath(path, src))
    return os.path.normpath(found) if found else None


def run_words(text):
    """The words of a RUN (shell form), for searching."""
    return re.split(r"[\s;&|()<>]+", text)
