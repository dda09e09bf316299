"""Run a benchmark or analysis command and keep what it printed, for the generated docs.

    python experiments/record_output.py docs/benchmarks/bench_maps.json -- \\
        python experiments/bench_maps.py

writes ``OUT`` (JSON): the command, when it ran, the load average before and after, the
package version and the git commit of the checkout it imports, the exit code and everything
it printed on stdout. ``experiments/make_docs.py``
shows each record in ``docs/speed.md`` as it was printed, so a figure quoted in the docs comes
from a record anyone can rerun rather than from a hand-typed table. ``OUT`` must be a new file
or a record this script wrote (never one of the command's own files). A command that fails
(a non-zero exit) records nothing, so a broken re-run never replaces a good record.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import cct_drake

KIND = "cct_drake.output_record/1"
ENV_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "PYTHONPATH")
"""Environment variables that change what a benchmark measures (its threads, or which code it
imports: a ``PYTHONPATH`` to another checkout), written before the command."""


def package_commit() -> str | None:
    """The git commit of the cct_drake checkout this process imports (``+changes`` when its
    tracked files differ from it), or None outside a git checkout: which code a record
    measured."""
    folder = Path(cct_drake.__file__).resolve().parent
    try:
        head = subprocess.run(["git", "-C", str(folder), "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, check=True).stdout.strip()
        changed = subprocess.run(["git", "-C", str(folder), "status", "--porcelain",
                                  "--untracked-files=no"], capture_output=True, text=True,
                                 check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
    return head + ("+changes" if changed else "")


def _is_record(path: Path) -> bool:
    try:
        return json.loads(path.read_text()).get("kind") == KIND
    except (OSError, ValueError, AttributeError):
        return False


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="the record to write (JSON)")
    parser.add_argument("command", nargs=argparse.REMAINDER,
                        help="-- then the command, e.g. -- python experiments/bench_maps.py")
    args = parser.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("give the command after --")
    if args.out.exists() and not _is_record(args.out):
        parser.error(f"{args.out} exists and is not a record of this script; give a new path")
    if any(Path(part).resolve() == args.out.resolve() for part in command):
        parser.error(f"{args.out} is also an argument of the command")
    load_before = os.getloadavg()[0]
    started = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    run = subprocess.run(command, capture_output=True, text=True)
    sys.stderr.write(run.stderr)
    sys.stdout.write(run.stdout)
    if run.returncode:  # a failed run records nothing: an earlier good record stays
        print(f"record_output: the command exited with {run.returncode}; {args.out} was not "
              "written", file=sys.stderr)
        return run.returncode
    variables = {k: os.environ[k] for k in ENV_VARIABLES if k in os.environ}
    shown = " ".join([*(f"{k}={v}" for k, v in variables.items()), *command])
    record = {"kind": KIND, "command": shown, "started": started,
              "load_average": [load_before, os.getloadavg()[0]], "cpu_count": os.cpu_count(),
              "python": platform.python_version(), "cct_drake_version": cct_drake.__version__,
              "commit": package_commit(), "returncode": run.returncode, "stdout": run.stdout}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(record, indent=1) + "\n")
    return run.returncode


if __name__ == "__main__":
    sys.exit(main())
