"""The docs stay true to the code: every ``cct-drake`` command line shown in README.md and
docs/*.md parses (its command has a ``--help``, and every flag it names is one of that
command's), and the generated pages are what ``experiments/make_docs.py`` writes from the
shipped run directories and benchmark reports."""

import re
import shlex
import sys
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from cct_drake.cli import app

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
sys.path.insert(0, str(ROOT / "experiments"))
import make_docs  # noqa: E402

CLICK = typer.main.get_command(app)


def code_chunks(text: str) -> list[str]:
    """The code of a Markdown text: its fenced blocks and its inline code spans (each span
    one line)."""
    fenced = re.findall(r"^```[^\n]*\n(.*?)^```", text, flags=re.S | re.M)
    prose = re.sub(r"^```[^\n]*\n.*?^```", "", text, flags=re.S | re.M)
    spans = re.findall(r"`((?:[^`\n]|\n(?!\n))+)`", prose)  # a span may wrap, within a paragraph
    return [*fenced, *(span.replace("\n", " ") for span in spans)]


def command_lines(text: str) -> list[str]:
    """Every ``cct-drake ...`` invocation in the code of ``text``, continuation lines joined,
    cut at a comment or a shell operator."""
    found = []
    for chunk in code_chunks(text):
        for line in chunk.replace("\\\n", " ").splitlines():
            for match in re.finditer(r"(?:^|[\s/])cct-drake(?=\s|$)(.*)", line):
                command = re.split(r"\s#|&&|\|\||;|\|", match.group(1))[0]
                found.append(" ".join(command.split()))
    return found


def _flags_and_command(line: str) -> tuple[list[str], str | None, list[str]]:
    """``(global flags, command, its flags)``; a placeholder command (``COMMAND``) is None."""
    tokens = shlex.split(line.replace("[", " ").replace("]", " ").replace("…", ""))
    before, command, after = [], None, []
    for i, token in enumerate(tokens):
        if re.match(r"--?[A-Za-z]", token):
            (after if command else before).append(token)
        elif command is None and not (i and tokens[i - 1] == "--plugin"):
            command = token
    return [f.split("=")[0] for f in before], command, [f.split("=")[0] for f in after]


def _options(command) -> set[str]:
    return {o for p in command.params for o in (*p.opts, *p.secondary_opts)} | {"--help"}


SHOWN = sorted({(path.name, line) for path in DOCS for line in command_lines(path.read_text())})


def test_the_docs_show_command_lines():
    commands = {_flags_and_command(line)[1] for _, line in SHOWN}
    assert {"experiment", "solve", "compare", "calibrate", "reproduce"} <= commands


@pytest.mark.parametrize("source, line", SHOWN)
def test_every_command_line_in_the_docs_parses(source, line):
    global_flags, name, flags = _flags_and_command(line)
    assert set(global_flags) <= _options(CLICK), f"{source}: {line}"
    if name is None:  # options of cct-drake itself
        assert CliRunner().invoke(app, ["--help"]).exit_code == 0
        return
    commands = list(CLICK.commands.values()) if name == "COMMAND" else [
        CLICK.commands.get(name)]
    assert None not in commands, f"{source}: unknown command {name!r} in {line!r}"
    for command in commands:
        help_run = CliRunner().invoke(app, [command.name, "--help"])
        assert help_run.exit_code == 0, help_run.output
        unknown = set(flags) - _options(command)
        assert not unknown, f"{source}: {command.name} has no {sorted(unknown)} ({line!r})"


def test_the_reader_finds_commands_in_blocks_and_spans():
    text = ("run `cct-drake solve C --alpha 0.1` or\n```bash\n.venv/bin/cct-drake experiment C \\\n"
            "    --out D  # a comment --nope\ncct-drake --version && ls\n```\n")
    assert command_lines(text) == ["experiment C --out D", "--version", "solve C --alpha 0.1"]
    assert _flags_and_command("--plugin p.py solve C [--beta 0.1]") == (
        ["--plugin"], "solve", ["--beta"])
    assert _flags_and_command("COMMAND --help") == ([], "COMMAND", ["--help"])


def test_a_flag_that_does_not_exist_is_caught():
    command = CLICK.commands["solve"]
    _, _, flags = _flags_and_command("solve C --problem 1 --alpah 0.1")
    assert set(flags) - _options(command) == {"--alpah"}


def test_every_test_the_docs_name_exists():
    """``tests/f.py::name`` and a following ``::name`` (same file) name test functions."""
    named = 0
    for path in DOCS:
        for file, first, others in re.findall(r"`(tests/[\w/]+\.py)::(\w+)`((?:, `::\w+`)*)",
                                     path.read_text()):
            source = (ROOT / file).read_text()
            for name in [first, *re.findall(r"::(\w+)", others)]:
                assert re.search(rf"^def {name}\b", source, flags=re.M), f"{path.name}: {name}"
                named += 1
    assert named >= 10


def test_the_generated_pages_are_what_the_script_writes():
    generated = make_docs.pages(ROOT / "docs" / "run-dirs", ROOT / "docs" / "benchmarks",
                                ROOT / "docs", ROOT / "README.md")
    assert any(p.parent.name == "results" for p in generated) and ROOT / "docs" / "speed.md" in (
        generated)
    # the README's speed targets are the records' lines, the rest of it untouched
    targets = make_docs.target_lines(sorted((ROOT / "docs" / "benchmarks").glob("*.json")))
    assert any("ompl-rrt on polygons" in line for line in targets)
    assert all(line in generated[ROOT / "README.md"] for line in targets)
    for path, text in generated.items():
        assert path.is_file(), f"{path} is missing: run python experiments/make_docs.py"
        assert path.read_text() == text, f"{path} is out of date: run experiments/make_docs.py"
    on_disk = set((ROOT / "docs" / "results").glob("*.md"))
    assert on_disk == {p for p in generated if p.parent.name == "results"}


def test_the_script_leaves_a_hand_written_page_alone(tmp_path, capsys):
    runs = ROOT / "docs" / "run-dirs"
    first = sorted(p for p in runs.iterdir() if p.is_dir())[0]
    page = tmp_path / "results" / f"{first.name}.md"
    page.parent.mkdir()
    page.write_text("# written by hand\n")
    code = make_docs.main(["--runs", str(runs), "--benchmarks", str(tmp_path / "none"),
                           "--out", str(tmp_path)])
    assert code == 2 and page.read_text() == "# written by hand\n"
    assert "not generated by this script" in capsys.readouterr().err
    page.unlink()
    assert make_docs.main(["--runs", str(runs), "--benchmarks", str(tmp_path / "none"),
                           "--out", str(tmp_path)]) == 0
    assert page.read_text().startswith(make_docs.MARK)
    assert make_docs.main(["--runs", str(runs), "--benchmarks", str(tmp_path / "none"),
                           "--out", str(tmp_path), "--check"]) == 0


def test_a_run_with_more_calibration_draws_gets_their_mean_minimum_and_verdicts(tmp_path):
    """``draws.csv`` beside a run's summary: its cells are summarised over the run and the
    draws, and a draw whose coverage falls far below 1 - α is counted as not holding."""
    import shutil

    import pandas as pd

    run = tmp_path / "runs" / "dubins"
    shutil.copytree(ROOT / "docs" / "run-dirs" / "dubins", run)
    summary = pd.read_csv(run / "summary.csv")
    failing = summary.assign(seed=2)
    first = failing.index[failing["n_found"] > 0][0]
    failing.loc[first, "coverage"] = 0.0
    pd.concat([summary.assign(seed=1), failing]).to_csv(run / "draws.csv", index=False)
    page = make_docs.results_page(run)
    section = page[page.index("## Over calibration draws"):]
    assert "seeds 1, 2" in section and "--draws 2 --first-seed 1" in section
    rows = [line for line in section.splitlines() if line.startswith("| beta=")]
    assert len(rows) == len(summary)
    cell = summary.loc[first]
    broken = next(r for r in rows if f"| {cell.score} | {cell.level:.3f} |" in r
                  and r.startswith(f"| {cell.true_system} |"))
    assert broken.endswith("| 2 of 3 |")
    assert sum(r.endswith("| 3 of 3 |") for r in rows) >= len(rows) // 2


def test_a_recorded_command_output_is_shown_as_printed_and_never_overwrites_a_foreign_file(
        tmp_path, capsys):
    """``record_output.py`` keeps a command's printed output with the command; ``make_docs``
    shows it verbatim in the speed page; a file that is not a record is never replaced."""
    import record_output as record
    out = tmp_path / "bench" / "demo.json"
    assert record.main([str(out), "--", sys.executable, "-c", "print('median 1.25 ms')"]) == 0
    page = make_docs.speed_page([out])
    assert "## demo" in page and "median 1.25 ms" in page and "print('median 1.25 ms')" in page
    foreign = tmp_path / "mine.json"
    foreign.write_text('{"mine": true}')
    with pytest.raises(SystemExit) as refused:
        record.main([str(foreign), "--", sys.executable, "-c", "print(1)"])
    assert refused.value.code == 2 and foreign.read_text() == '{"mine": true}'
    assert "is not a record of this script" in capsys.readouterr().err
    assert record.main([str(out), "--", sys.executable, "-c", "print(2)"]) == 0  # its own


def test_the_readme_block_needs_its_markers():
    reports = sorted((ROOT / "docs" / "benchmarks").glob("*.json"))
    begin, end = make_docs.README_BLOCK
    text = make_docs.readme_with_targets(f"# title\n{begin}\nstale\n{end}\nrest\n", reports)
    assert text.startswith(f"# title\n{begin}\n- [") and text.endswith(f"{end}\nrest\n")
    assert "stale" not in text
    with pytest.raises(ValueError, match="needs one"):
        make_docs.readme_with_targets("# no markers\n", reports)


def test_the_readme_stays_within_12_kb():
    """Issue 23's bound: the README is what it is, the quick start, the pipeline, the minimum
    of the API and CLI, and links; the rest lives in docs/."""
    assert (ROOT / "README.md").stat().st_size <= 12_000
