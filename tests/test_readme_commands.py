"""Every shell command the README shows runs as shown, right after its two set-up commands.

The commands are read from README.md's ```bash / ```console blocks (and, below, from the
blocks of docs/cli.md and docs/service.md that use the files in examples/) and run as written,
each through ``bash -c`` in the repository root, as real subprocesses: ``allocsvc serve`` is a
real service in the background, stopped with SIGTERM at the end of its block (exit code 0,
nothing on stdout). Only the environment differs from a user's terminal: ALLOCSVC_ENDPOINT
names a free port, so that ``serve``, ``demo``, ``query`` and ``info`` meet there instead of on
7447; PATH starts with this interpreter's scripts directory and PYTHONPATH with this checkout.

A command fails the test if it exits non-zero, and a ```console block's command if its stdout
is not the output shown under it. The set-up block itself is checked to be exactly the two
set-up commands: ``pip install -e .`` is what made ``allocsvc`` available here (it must be on
PATH), and ``bash .ci/run`` is what runs this test; the ``allocsvc demo`` after the install
runs like every other command.
"""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from .stderr_lines import StderrLines

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
SHELL_LANGUAGES = ("bash", "console", "sh", "shell")
SET_UP = ("python3 -m pip install -e . && allocsvc demo", "bash .ci/run")
"""The README's set-up block, command by command."""
INSTALL = "python3 -m pip install -e . && "
"""The set-up step before ``allocsvc demo``: done before the tests run (it is how they run)."""
COMMAND_TIMEOUT = 300.0
READY_TIMEOUT = 120.0
STOP_TIMEOUT = 60.0


@dataclass(frozen=True)
class Command:
    """One command of a block: its text as shown, and for ```console the output shown."""

    text: str
    line: int
    output: str | None = None


@dataclass(frozen=True)
class Block:
    """One fenced shell block of a Markdown file."""

    path: Path
    language: str
    line: int
    commands: tuple[Command, ...]

    @property
    def name(self) -> str:
        return f"{self.path.name}:{self.line}"


def shell_blocks(path: Path) -> list[Block]:
    """The ```bash / ```console / ```sh blocks of `path`, with their commands.

    In a bash/sh block every line that is not blank or a comment is a command (a line ending in
    a backslash continues on the next). In a console block a command is a line starting with
    ``$ ``; the lines up to the next one are its output.
    """
    lines = path.read_text(encoding="utf-8").splitlines()
    blocks: list[Block] = []
    index = 0
    while index < len(lines):
        fence = re.fullmatch(r"```(\w*)\s*", lines[index])
        if not fence:
            index += 1
            continue
        start, language, body = index + 1, fence.group(1), []
        index += 1
        while index < len(lines) and lines[index].strip() != "```":
            body.append((index + 1, lines[index]))
            index += 1
        index += 1
        if language in SHELL_LANGUAGES:
            parse = _console_commands if language == "console" else _script_commands
            blocks.append(Block(path, language, start, tuple(parse(body))))
    return blocks


def _script_commands(body: list[tuple[int, str]]) -> list[Command]:
    commands: list[Command] = []
    pending: list[str] = []
    first = 0
    for number, text in body:
        if not pending and (not text.strip() or text.lstrip().startswith("#")):
            continue
        if not pending:
            first = number
        pending.append(text)
        if not text.endswith("\\"):
            commands.append(Command("\n".join(pending), first))
            pending = []
    assert not pending, f"line {first}: a continued command that never ends"
    return commands


def _console_commands(body: list[tuple[int, str]]) -> list[Command]:
    commands: list[Command] = []
    for number, text in body:
        if text.startswith("$ "):
            commands.append(Command(text[2:], number, ""))
        else:
            assert commands, f"line {number}: console output before any '$ ' command"
            last = commands[-1]
            commands[-1] = Command(last.text, last.line, f"{last.output}{text}\n")
    return commands


def words(command: Command) -> list[str]:
    """The command's words, comments dropped (what decides how it is run)."""
    return shlex.split(command.text, comments=True)


def is_service(command: Command) -> bool:
    """``allocsvc serve ...``: runs until stopped, so it runs in the background."""
    return words(command)[:2] == ["allocsvc", "serve"]


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
        return port


def command_env(endpoint: str) -> dict[str, str]:
    """A user's environment after the set-up, the endpoint moved to a free port."""
    scripts = str(Path(sys.executable).parent)  # where `pip install -e .` put `allocsvc`
    path = os.environ.get("PYTHONPATH")
    return {
        **os.environ,
        "PATH": scripts + os.pathsep + os.environ.get("PATH", ""),
        "PYTHONPATH": str(ROOT) + (os.pathsep + path if path else ""),
        "ALLOCSVC_ENDPOINT": endpoint,
    }


class Service:
    """A background ``allocsvc serve`` command, started as shown; ready once it says so."""

    def __init__(self, command: Command, cwd: Path, env: dict[str, str]) -> None:
        self.command = command
        self.process = subprocess.Popen(
            ["bash", "-c", f"exec {command.text}"],
            cwd=cwd,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            start_new_session=True,
        )
        self.stderr = StderrLines(self.process)
        self.stderr.wait_for("allocsvc: serving", READY_TIMEOUT, repr(command.text))

    def stop(self) -> tuple[int, bytes]:
        """SIGTERM; the exit code and what it wrote on stdout."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
        try:
            code = self.process.wait(STOP_TIMEOUT)
        except subprocess.TimeoutExpired:
            os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait(10)
            raise AssertionError(
                f"{self.command.text!r} did not stop in {STOP_TIMEOUT} s"
            ) from None
        self.stderr.join()
        assert self.process.stdout is not None
        return code, self.process.stdout.read()


def run_command(
    command: Command, cwd: Path, env: dict[str, str]
) -> subprocess.CompletedProcess[str]:
    """Run one foreground command as shown; it must exit 0 (and print what is shown)."""
    result = subprocess.run(
        ["bash", "-c", command.text],
        cwd=cwd,
        env=env,
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=COMMAND_TIMEOUT,
        check=False,
    )
    where = f"line {command.line}: {command.text!r}"
    assert result.returncode == 0, f"{where} exited {result.returncode}:\n{result.stderr[-3000:]}"
    if command.output is not None:
        assert result.stdout == command.output, (
            f"{where}: the output differs from the one shown\n"
            f"shown:\n{command.output}\nprinted:\n{result.stdout}"
        )
    return result


def run_block(block: Block, cwd: Path = ROOT) -> dict[str, subprocess.CompletedProcess[str]]:
    """Run every command of `block` in order; return the results by command text."""
    env = command_env(f"tcp/127.0.0.1:{free_port()}")
    services: list[Service] = []
    results: dict[str, subprocess.CompletedProcess[str]] = {}
    try:
        for command in block.commands:
            if is_service(command):
                services.append(Service(command, cwd, env))
            else:
                results[command.text] = run_command(command, cwd, env)
    finally:
        stopped = [(service.command.text, *service.stop()) for service in services]
    for text, code, out in stopped:
        assert code == 0 and out == b"", f"{text!r}: exit {code}, stdout {out[:300]!r}"
    return results


def result_of(results: dict[str, subprocess.CompletedProcess[str]], start: str) -> Any:
    """The JSON stdout of the one command that starts with `start`."""
    found = [result for text, result in results.items() if text.startswith(start)]
    assert len(found) == 1, f"expected one command starting {start!r}, got {list(results)}"
    return json.loads(found[0].stdout)


README_BLOCKS = shell_blocks(README)


def test_the_readme_shows_shell_blocks_and_the_set_up_comes_first() -> None:
    assert len(README_BLOCKS) >= 3, [block.name for block in README_BLOCKS]
    set_up = README_BLOCKS[0]
    assert tuple(command.text for command in set_up.commands) == SET_UP, (
        f"{set_up.name}: the set-up block changed; update SET_UP and how this test runs it"
    )
    assert shutil.which("allocsvc", path=command_env("")["PATH"]), (
        "`allocsvc` is not on PATH: run `python3 -m pip install -e .` (the first set-up command)"
    )


def test_the_readme_set_up_demo_runs_as_shown() -> None:
    demo = README_BLOCKS[0].commands[0]
    assert demo.text.startswith(INSTALL)
    after_install = Command(demo.text.removeprefix(INSTALL), demo.line)
    assert words(after_install) == ["allocsvc", "demo"]
    block = Block(README, "bash", README_BLOCKS[0].line, (after_install,))
    out = run_block(block)["allocsvc demo"].stdout
    assert out.startswith("# request to allocsvc/solve\n"), out[:300]
    reply = json.loads(out.split("# reply\n", 1)[1])
    assert reply["status"] == "optimal" and reply["cross_check"]["agrees"] is True


@pytest.mark.parametrize("block", README_BLOCKS[1:], ids=[b.name for b in README_BLOCKS[1:]])
def test_every_other_readme_shell_block_runs_as_shown(block: Block) -> None:
    assert block.commands, f"{block.name}: an empty shell block"
    results = run_block(block)
    if any(text.startswith("allocsvc query solve examples/box.json") for text in results):
        reply = result_of(results, "allocsvc query solve examples/box.json")
        assert reply["id"] == "box-1" and reply["status"] == "optimal"
        assert reply["cross_check"]["agrees"] is True  # "the reply, cross-checked"
    if any(text.startswith("allocsvc info") for text in results):
        info = result_of(results, "allocsvc info")
        assert info["name"] == "allocsvc" and info["solvers"], info


def test_the_readme_solve_example_is_checked_against_its_output() -> None:
    """The test above compares it; this pins that the README still shows it with its output."""
    shown = [
        c for b in README_BLOCKS for c in b.commands if c.text == "allocsvc solve examples/box.json"
    ]
    assert len(shown) == 1 and shown[0].output, (
        "README: `$ allocsvc solve examples/box.json` + output"
    )
    assert json.loads(shown[0].output)["id"] == "box-1"


# -- docs/service.md and docs/cli.md: the blocks that use the files in examples/ -----------------

SERVICE_DOC = ROOT / "docs" / "service.md"
CLI_DOC = ROOT / "docs" / "cli.md"
SERVE_ALTERNATIVES = (
    "allocsvc serve",
    "allocsvc serve --listen tcp/0.0.0.0:7447",
    "allocsvc serve --connect tcp/router.local:7447",
    "allocsvc serve --config deploy/service-behind-router.json5",
)
"""docs/service.md's first block: four ways to start one service, not a sequence to run."""


def test_docs_service_blocks_run_as_shown() -> None:
    blocks = shell_blocks(SERVICE_DOC)
    assert len(blocks) == 2, [block.name for block in blocks]
    alternatives, queries = blocks
    # The alternatives are not run one after another (7447 on every interface, a router
    # named router.local): their words are pinned, and the config file must ship.
    assert tuple(" ".join(words(c)) for c in alternatives.commands) == SERVE_ALTERNATIVES
    assert (ROOT / "deploy" / "service-behind-router.json5").is_file()
    service = Command("allocsvc serve", alternatives.commands[0].line)
    results = run_block(Block(SERVICE_DOC, "bash", queries.line, (service, *queries.commands)))
    assert result_of(results, "allocsvc query solve")["status"] == "optimal"
    split = result_of(results, "allocsvc query allocsvc/decompose")
    assert split["id"] == "measured-1" and split["counteractive_norm"] > 10.0
    assert result_of(results, "allocsvc info")["name"] == "allocsvc"


def test_docs_cli_blocks_run_as_shown(tmp_path: Path) -> None:
    """In a scratch copy of examples/: the commands write plan.json and docs/img/*.png."""
    blocks = shell_blocks(CLI_DOC)
    assert [block.language for block in blocks] == ["console", "sh"], [b.name for b in blocks]
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    (tmp_path / "docs" / "img").mkdir(parents=True)
    for block in blocks:
        run_block(block, cwd=tmp_path)
    plan = json.loads((tmp_path / "plan.json").read_text(encoding="utf-8"))
    assert plan["status"] == "optimal"
    assert (tmp_path / "docs" / "img" / "carry_and_turn.png").stat().st_size > 20_000
    # The hand sample the page quotes (left arm, t = 1.5 s) is this plan's, to its digits.
    quoted = json.loads(CLI_DOC.read_text(encoding="utf-8").split("```json\n")[1].split("```")[0])
    left = next(arm for arm in plan["arms"] if arm["name"] == "left")
    sample = next(s for s in left["samples"] if abs(s["t"] - quoted["t"]) < 1e-12)
    assert_rounded_equal(quoted, sample, str(quoted))


def assert_rounded_equal(shown: Any, actual: Any, where: str) -> None:
    """Every number `shown` equals `actual` rounded to the digits shown."""
    if isinstance(shown, dict):
        for key, value in shown.items():
            assert_rounded_equal(value, actual[key], f"{where}.{key}")
    elif isinstance(shown, list):
        assert len(shown) == len(actual), where
        for index, (value, real) in enumerate(zip(shown, actual, strict=True)):
            assert_rounded_equal(value, real, f"{where}[{index}]")
    elif isinstance(shown, bool) or not isinstance(shown, int | float):
        assert shown == actual, where
    else:
        text = repr(float(shown))
        digits = len(text.split(".")[1]) if "." in text and "e" not in text else 0
        assert abs(float(actual) - float(shown)) <= 0.5 * 10.0**-digits + 1e-12, (
            f"{where}: shown {shown}, plan has {actual}"
        )
