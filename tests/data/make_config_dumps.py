"""Generate the golden config dumps of ``tests/data/config_dumps.json``.

Calibration identities and store hashes are built from a config's ``model_dump``, so a change
to one silently orphans every calibration file and store made before it. The golden file holds
the dump of every shipped config (``shipped``) and of a set of hand-picked sections
(``sections``); ``tests/test_config.py`` compares today's dumps with it.

    python tests/data/make_config_dumps.py            # add the dumps of new shipped configs
    python tests/data/make_config_dumps.py --check    # list the configs whose dump differs

Adding never rewrites an existing entry: a dump that differs is a change of every identity
made from it, which is a decision to make on purpose (``--replace NAME`` does it for one
config, in its own commit, saying why).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "experiments" / "configs"
GOLDEN = Path(__file__).resolve().parent / "config_dumps.json"


def shipped_dump(path: Path) -> dict:
    """The JSON dump of one shipped config, as the identities see it."""
    from cct_drake.config import ExperimentConfig, TrainConfig, load_config

    model = TrainConfig if path.name.startswith("train_") else ExperimentConfig
    return json.loads(json.dumps(load_config(path, model).model_dump(mode="json")))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only list what differs")
    parser.add_argument("--replace", action="append", default=[], metavar="NAME",
                        help="rewrite the entry of this config (e.g. dubins.yaml)")
    args = parser.parse_args()
    golden = json.loads(GOLDEN.read_text())
    shipped = golden["shipped"]
    changed = False
    for path in sorted(CONFIGS.glob("*.yaml")):
        dump = shipped_dump(path)
        if path.name not in shipped:
            print(f"{path.name}: new")
        elif shipped[path.name] != dump:
            print(f"{path.name}: differs" + ("" if path.name in args.replace else
                                              " (kept; --replace to rewrite it)"))
            if path.name not in args.replace:
                continue
        else:
            continue
        if not args.check:
            shipped[path.name] = dump
            changed = True
    for name in sorted(set(shipped) - {p.name for p in CONFIGS.glob("*.yaml")}):
        print(f"{name}: no longer shipped (kept)")
    if changed:
        golden["shipped"] = dict(sorted(shipped.items()))
        GOLDEN.write_text(json.dumps(golden, indent=1, sort_keys=False) + "\n")
        print(f"wrote {GOLDEN.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
