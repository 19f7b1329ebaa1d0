"""The README's examples run as written (docs that match the code)."""

import argparse
import os
import re
import shlex

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_readme_python_examples_run():
    text = readme()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "the README shows how to test a block of your own"
    for code in blocks:
        exec(compile(code, "README.md", "exec"), {})  # noqa: S102 - our own README


def readme() -> str:
    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as fh:
        return fh.read()


def readme_commands() -> list[tuple[str, bool]]:
    """(command line, complete) of every ``acsflow ...`` the README shows: the lines of its
    code blocks (``$ `` prompts dropped, ``\\`` continuations joined; complete: a command as
    run, not a synopsis with ``A|B`` or ``[...]``) and its inline ``acsflow ...`` spans."""
    text = readme()
    found = []
    for block in re.findall(r"```(?:console|bash)\n(.*?)```", text, re.S):
        for line in block.replace("\\\n", " ").splitlines():
            line = line.removeprefix("$ ")
            if line.startswith("acsflow "):
                unquoted = re.sub(r"'[^']*'|\"[^\"]*\"", "", line).split("#")[0]
                found.append((line, not re.search(r"[|\[]", unquoted)))
    found += [(span, False) for span in re.findall(r"`(acsflow [^`]+)`", text)]
    return found


def command_of(parser: argparse.ArgumentParser, words: list[str]):
    """The (sub)parser that ``words`` (after ``acsflow``) name, and the words it reads."""
    while words:
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs or words[0] not in subs[0].choices:
            break
        parser, words = subs[0].choices[words[0]], words[1:]
    return parser, words


def test_readme_commands_and_options_exist_in_the_parser():
    from acsflow.cli import build_parser

    commands = readme_commands()
    assert sum(complete for _, complete in commands) >= 10, "the README shows commands run"
    parser = build_parser()
    for line, complete in commands:
        words = shlex.split(line, comments=True)[1:]
        command, rest = command_of(parser, words)
        assert command is not parser, f"README: {line!r}: no such command"
        options = [w.strip("[]").split("=")[0] for w in rest if w.lstrip("[").startswith("--")]
        unknown = [o for o in options if o not in command._option_string_actions]
        assert not unknown, f"README: {line!r}: {command.prog} has no {unknown}"
        if complete:  # as run: the whole line parses (positionals, choices, types)
            try:
                parser.parse_args(words)
            except SystemExit:
                pytest.fail(f"README: {line!r} does not parse")


def test_readme_make_targets_exist_in_the_makefile():
    with open(os.path.join(ROOT, "Makefile"), encoding="utf-8") as fh:
        targets = set(re.findall(r"^([a-z][a-z-]*):", fh.read(), re.M))
    named = set(re.findall(r"\bmake ([a-z][a-z-]*)", readme()))
    assert {"demo", "test"} <= named
    assert named <= targets, f"the README names make targets {sorted(named - targets)}"
