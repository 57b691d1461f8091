"""README.md's code runs: every Python block executed in order, every shell command parsed.

The Python blocks run one after the other in one namespace (as a reader types them), in a
temporary working directory. In the shell blocks of README.md and of docs/, every ``mpcpush
...`` command is parsed by the CLI's own parser (its subcommand and flags exist and take those
values) and every ``pip install`` names extras that pyproject.toml defines; the TOML blocks are
valid sweep specs.
"""

from __future__ import annotations

import re
import shlex
import sys
from pathlib import Path

import pytest

from mpcpush.cli import parser

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
FENCE = re.compile(r"^```(\w+)\n(.*?)^```", flags=re.S | re.M)
BLOCKS = FENCE.findall(README)
DOCS = sorted((ROOT / "docs").glob("*.md"))
DOC_BLOCKS = [block for path in DOCS for block in FENCE.findall(path.read_text())]
"""The blocks of the long sections that moved from README to docs/."""

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def blocks(kind: str, docs: bool = False) -> list[str]:
    """The code of README's blocks of language ``kind`` (and of docs/'s with ``docs``)."""
    return [code for lang, code in BLOCKS + (DOC_BLOCKS if docs else []) if lang == kind]


def commands() -> list[str]:
    """The single commands of the shell blocks of README and docs/ (comments dropped, ``&&``
    chains split)."""
    out = []
    for code in blocks("bash", docs=True):
        for line in code.splitlines():
            line = line.split("#", 1)[0].strip()
            out += [part.strip() for part in line.split("&&") if part.strip()]
    return out


def test_readme_has_the_two_quick_start_commands() -> None:
    """The quick start is two commands: install and push, install the tests and run them."""
    assert 'pip install . && mpcpush push --out push_out' in blocks("bash")[0]
    assert 'pip install ".[test]" && pytest' in blocks("bash")[1]


def test_python_blocks_run(tmp_path, monkeypatch) -> None:
    """Every Python block of README runs, in order, without an error."""
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "__readme__"}
    code = blocks("python")
    assert len(code) >= 3
    for k, block in enumerate(code):
        exec(compile(block, f"README.md python block {k}", "exec"), namespace)


@pytest.mark.parametrize("command", [c for c in commands() if c.startswith("mpcpush ")])
def test_shell_commands_parse(command: str) -> None:
    """Each ``mpcpush`` command of README is accepted by the CLI's parser as written."""
    parser().parse_args(shlex.split(command)[1:])


def test_pip_extras_exist() -> None:
    """Each extra README installs (``pip install ".[a,b]"``) is defined in pyproject.toml."""
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    named = {e for c in commands() for group in re.findall(r'"\.\[([^\]]+)\]"', c)
             for e in group.split(",")}
    assert named and named <= set(extras)


def test_toml_blocks_are_valid_sweep_specs(tmp_path) -> None:
    """The sweep spec shown in README loads and validates."""
    from mpcpush.sweeps.spec import load_sweep

    specs = blocks("toml", docs=True)
    assert specs
    for k, text in enumerate(specs):
        path = tmp_path / f"spec{k}.toml"
        path.write_text(text)
        assert load_sweep(path).runs
