"""`--baseline REV` for every bench script: the same bench on another revision, same sitting, side by side.

    if __name__ == "__main__":
        baseline.main_or_compare(main)      # the one line each bench script ends with

Without `--baseline`, the script's `main` runs as before. With `--baseline REV` (a commit, a
branch, or the path of a checkout), REV's tree is found among the repository's git worktrees
(one already checked out at that commit is reused, e.g. /work/baseline-2179e89) or checked out
into a detached worktree under the temporary folder (kept there for the next run). Then this
script runs twice, as its own processes, one after the other on the same machine: here, and in
REV's checkout with PYTHONPATH at that checkout's src, both with the same other options. The
outputs are printed line by line: a line whose words match on both sides (its numbers apart)
shows this tree's numbers, REV's, and the ratio this/REV of each number that differs; lines on
one side only are printed as they are, marked. An older revision that lacks an option (argparse
answers "unrecognized arguments") is run again without those options, and a line says so; one
that lacks the script says so, and only this tree's figures are printed.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

_NUMBER = re.compile(r"-?\d{1,3}(?:,\d{3})+(?:\.\d+)?|-?\d+(?:\.\d+)?")  # 1,234.5 or 1234.5
_UNKNOWN = re.compile(r"error: unrecognized arguments: (.*)")
HERE = Path(__file__).resolve().parent.parent
"""The checkout this bench script belongs to."""


def _git(*args: str) -> str:
    return subprocess.run(["git", "-C", str(HERE), *args], capture_output=True, text=True, check=True).stdout


def checkout(rev: str) -> Path:
    """The root of a checkout of `rev`: the path itself if `rev` is a checkout's folder, else a git
    worktree at that commit (an existing one, or a new detached one under the temporary folder)."""
    if Path(rev).is_dir() and (Path(rev) / "src" / "rdbot").is_dir():
        return Path(rev).resolve()
    try:
        sha = _git("rev-parse", "--verify", f"{rev}^{{commit}}").strip()
    except subprocess.CalledProcessError:
        raise SystemExit(f"--baseline {rev}: not a commit of this repository nor a checkout's folder; "
                         "give a commit, a branch or a path") from None
    tree, head = None, None
    for line in _git("worktree", "list", "--porcelain").splitlines() + [""]:
        if line.startswith("worktree "):
            tree = line.removeprefix("worktree ")
        elif line.startswith("HEAD "):
            head = line.removeprefix("HEAD ")
        elif not line and tree and head == sha and Path(tree) != HERE and Path(tree).is_dir():
            return Path(tree)
    made = Path(tempfile.gettempdir()) / f"rdbot-baseline-{sha[:12]}"
    if not made.is_dir():
        print(f"(checking out {sha[:12]} into {made})", file=sys.stderr)
        _git("worktree", "add", "--detach", str(made), sha)
    return made


def _run(root: Path, script: str, args: list[str]) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(root / "src")}
    return subprocess.run([sys.executable, str(root / "bench" / script), *args], cwd=root, env=env,
                          capture_output=True, text=True)


def _without(args: list[str], dropped: list[str]) -> list[str]:
    """`args` less each dropped option and the values right after it (argparse lists both, in order)."""
    kept, at, k = [], 0, 0
    while k < len(args):
        if at < len(dropped) and args[k] == dropped[at] and args[k].startswith("-"):
            at, k = at + 1, k + 1
            while k < len(args) and at < len(dropped) and args[k] == dropped[at] != "" and args[k][0] != "-":
                at, k = at + 1, k + 1
            continue
        kept.append(args[k])
        k += 1
    return kept


def run_there(root: Path, script: str, args: list[str]) -> tuple[str, str]:
    """The script's output in the checkout at `root`, and a note (empty if all went as asked): options
    the revision does not know are dropped and the script run again."""
    if not (root / "bench" / script).is_file():
        return "", f"{root.name} has no bench/{script}: only this tree's figures follow"
    done = _run(root, script, args)
    unknown = _UNKNOWN.search(done.stderr)
    note = ""
    if done.returncode and unknown:
        dropped = unknown.group(1).split()
        args = _without(args, dropped)
        note = f"{root.name} does not know {' '.join(dropped)}: it ran without"
        done = _run(root, script, args)
    if done.returncode:
        tail = done.stderr.strip().splitlines()[-1:] or ["no message"]
        note = (note + "; " if note else "") + f"it failed (exit {done.returncode}): {tail[0]}"
    return done.stdout, note


def _template(line: str) -> str:
    return " ".join(_NUMBER.sub("#", line).split())  # the words, numbers and spacing aside


def _ratio(ours: str, theirs: str) -> str:
    a, b = float(ours.replace(",", "")), float(theirs.replace(",", ""))
    return "n/a" if b == 0 else f"{a / b:.2f}"


def side_by_side(ours: str, theirs: str, name: str) -> list[str]:
    """`ours` line by line; a line matching one of `theirs` (the same words) is followed by REV's
    numbers and the ratio of each that differs; REV's lines matching none are listed at the end."""
    pool: dict[str, list[str]] = {}
    for line in theirs.splitlines():
        pool.setdefault(_template(line), []).append(line)
    out = []
    for line in ours.splitlines():
        matches = pool.get(_template(line))
        if not line.strip() or not _NUMBER.search(line):
            out.append(line)
            if matches:
                matches.pop(0)
            continue
        if not matches:
            out.append(f"{line}    [not in {name}]")
            continue
        other = matches.pop(0)
        pairs = [(a, b) for a, b in zip(_NUMBER.findall(line), _NUMBER.findall(other), strict=True) if a != b]
        out.append(line)
        if pairs:
            out.append(f"      {name}: {' '.join(b for _, b in pairs):<24} this/{name}: "
                       + " ".join(_ratio(a, b) for a, b in pairs))
    left = [line for lines in pool.values() for line in lines if line.strip() and _NUMBER.search(line)]
    if left:
        out.append(f"  lines only {name} printed:")
        out += [f"    {line}" for line in left]
    return out


def compare(rev: str, script: str, args: list[str]) -> None:
    """Run bench/`script` with `args` here and in `rev`'s checkout, then print both side by side."""
    root = checkout(rev)
    name = rev if not Path(rev).is_dir() else root.name
    print(f"(running bench/{script} here, then in {root} as {name})", file=sys.stderr, flush=True)
    here = _run(HERE, script, args)
    if here.returncode:
        sys.stderr.write(here.stderr)
        raise SystemExit(here.returncode)
    theirs, note = run_there(root, script, args)
    print(f"bench/{script} {' '.join(args)}: this tree ({HERE.name}) beside {name}, same sitting")
    if note:
        print(f"  note: {note}")
    print("\n".join(side_by_side(here.stdout, theirs, name) if theirs else here.stdout.splitlines()))


def main_or_compare(main: Callable[[], None]) -> None:
    """`main()`, or with `--baseline REV` in the arguments, `compare` (see the module's docstring)."""
    args = sys.argv[1:]
    if "--baseline" not in args and not any(a.startswith("--baseline=") for a in args):
        main()
        return
    rest, rev = [], None
    items = iter(args)
    for arg in items:
        if arg == "--baseline":
            rev = next(items, None)
        elif arg.startswith("--baseline="):
            rev = arg.split("=", 1)[1]
        else:
            rest.append(arg)
    if not rev:
        raise SystemExit("--baseline needs a revision: a commit, a branch or a checkout's folder")
    compare(rev, Path(sys.argv[0]).name, rest)
