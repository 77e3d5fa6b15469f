#!/usr/bin/env python3
"""The results tables of docs/gravity.md and docs/sensitivity.md, regenerated
in place from the series in git (docs/results.md has scripts/results.sh).

    scripts/doc-tables.py                    regenerate the tables
    scripts/doc-tables.py --check            fail, with a diff, if a table differs
    scripts/doc-tables.py --analysed DIR     use DIR/<folder>/analysis, already made
    scripts/doc-tables.py --silo BIN         the silo binary (default target/release/silo)

Each table sits between two markers that name the command printing it:

    <!-- table: scripts/sensitivity-table.py runs/sensitivity-gravity/analysis/sensitivity.csv -->
    ...
    <!-- /table -->

A `rows:` marker instead of `table:` keeps the block's first two lines (a
table's header) and puts the command's output below them. A path
`runs/<folder>/analysis/...` is what `silo analyze runs/<folder>` writes: each
folder named is copied into a temporary folder, less its unfinished series
(`*.partial`), its analysis and its locks, and analysed there with figures
off (`silo analyze DIR --no-figures`). `runs/<folder>/analysis-unpooled/...`
is the same folder analysed with `--no-pool-replicates` (its variants
against the first baseline alone). Nothing under runs/ is written. Other
paths are read from the checkout.

A `probe:` marker names a command that runs simulations (a probe of
`examples/`, minutes each): it is run, and checked, only with
`SILO_DOC_PROBES=1`; otherwise its block is left as it is. Standard library
only.
"""

import difflib
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOCS = ["docs/gravity.md", "docs/sensitivity.md"]
# A block indented (in a list item) keeps its indentation.
MARKER = re.compile(r"^( *)<!-- (table|rows|probe): (.+?) -->\n(.*?)^\1<!-- /table -->", re.S | re.M)
ANALYSIS = re.compile(r"^runs/([^/]+)/analysis(-unpooled)?(/.*)?$")
PROBES = os.environ.get("SILO_DOC_PROBES") == "1"


def blocks(text):
    return list(MARKER.finditer(text))


def analysed_name(a):
    """The folder, under the analysed one, of an ANALYSIS match."""
    return a.group(1) + (".unpooled" if a.group(2) else "")


def folders(texts):
    """The runs/ folders whose analysis some table reads, as
    (folder, unpooled) pairs."""
    found = []
    for text in texts:
        for m in blocks(text):
            for word in shlex.split(m.group(3)):
                a = ANALYSIS.match(word)
                if a and (a.group(1), bool(a.group(2))) not in found:
                    found.append((a.group(1), bool(a.group(2))))
    return found


def copy_series(source, target):
    """A campaign's folder less what is not a finished result."""

    def skip(_dir, names):
        return [n for n in names if n.endswith(".partial") or n in ("analysis", "tasks")]

    shutil.copytree(source, target, ignore=skip)


def analyse(names, silo, into):
    for name, unpooled in names:
        target = into / (name + (".unpooled" if unpooled else ""))
        copy_series(ROOT / "runs" / name, target)
        subprocess.run(
            [silo, "analyze", str(target), "--no-figures"] + (["--no-pool-replicates"] if unpooled else []),
            check=True,
            stdout=subprocess.DEVNULL,
        )


def run(command, analysed):
    """The output of a marker's command, its analysis paths read in `analysed`."""
    words = []
    for word in shlex.split(command):
        a = ANALYSIS.match(word)
        if a:
            word = str(analysed / analysed_name(a) / "analysis") + (a.group(3) or "")
        elif word.startswith(("scripts/", "runs/")):
            word = str(ROOT / word)
        words.append(word)
    if words[0].endswith(".py"):
        words.insert(0, sys.executable)
    elif words[0] == "python3":
        words[0] = sys.executable
    out = subprocess.run(words, check=True, capture_output=True, text=True, cwd=ROOT)
    return out.stdout.strip("\n")


def regenerate(text, analysed):
    def put(m):
        indent, kind, command, old = m.group(1), m.group(2), m.group(3), m.group(4)
        if kind == "probe" and not PROBES:
            return m.group(0)
        body = run(command, analysed)
        if kind == "rows":
            header = [l.strip() for l in old.split("\n") if l.strip()][:2]
            body = "\n".join(header) + "\n" + body
        body = "\n".join(indent + l if l else l for l in body.split("\n"))
        return f"{indent}<!-- {kind}: {command} -->\n\n{body}\n\n{indent}<!-- /table -->"

    return MARKER.sub(put, text)


def main(argv):
    check, analysed, silo = False, None, str(ROOT / "target/release/silo")
    args = list(argv)
    while args:
        a = args.pop(0)
        if a == "--check":
            check = True
        elif a == "--analysed" and args:
            analysed = Path(args.pop(0))
        elif a == "--silo" and args:
            silo = args.pop(0)
        else:
            sys.exit(__doc__)
    texts = {doc: (ROOT / doc).read_text() for doc in DOCS}
    with tempfile.TemporaryDirectory() as tmp:
        if analysed is None:
            analysed = Path(tmp)
            analyse(folders(texts.values()), silo, analysed)
        differ = False
        for doc, text in texts.items():
            new = regenerate(text, analysed)
            if new == text:
                continue
            if check:
                differ = True
                sys.stdout.writelines(
                    difflib.unified_diff(
                        text.splitlines(keepends=True),
                        new.splitlines(keepends=True),
                        f"{doc} (in git)",
                        f"{doc} (from runs/)",
                    )
                )
            else:
                (ROOT / doc).write_text(new)
                print(f"{doc}: tables regenerated")
    if differ:
        sys.exit(
            "a table of the docs is not what its command prints from runs/: run scripts/doc-tables.py"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
