"""MkDocs hooks of the documentation site (mkdocs.yml).

- ``cli.md`` is generated at every build from the ``rlnn`` binary's ``--help`` pages, so that it
  cannot go stale. The binary is ``$RLNN_BIN`` when set, else the one ``cargo build -p rlnn-cli``
  builds in the profile ``$RLNN_CARGO_PROFILE`` names (the one scripts/dev-setup.sh built).
- Links to files of the repository outside ``docs/`` (``../sweeps/lr_hidden.toml``) work on the
  forge but are no pages of the site: they are pointed at the repository's copy.
- ``Docstrings``, a griffe extension: the native module's docstrings come from the built
  extension, and Sphinx roles (``:class:`Env```) render as code rather than as ``:class:``
  and a code span.
"""

from __future__ import annotations

import inspect
import json
import os
import posixpath
import re
import subprocess
from pathlib import Path
from typing import Any

import griffe
from mkdocs.config.defaults import MkDocsConfig
from mkdocs.structure.files import File, Files
from mkdocs.structure.pages import Page

ROOT = Path(__file__).resolve().parent.parent
CLI_PAGE = "cli.md"


def rlnn_binary() -> str:
    if os.environ.get("RLNN_BIN"):
        return os.environ["RLNN_BIN"]
    profile = os.environ.get("RLNN_CARGO_PROFILE", "ci")
    proc = subprocess.run(
        ["cargo", "build", "--quiet", "--profile", profile, "-p", "rlnn-cli", "--message-format=json-render-diagnostics"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    if proc.returncode != 0:
        raise RuntimeError(f"cargo build -p rlnn-cli failed (set RLNN_BIN to a built rlnn):\n{proc.stderr[-3000:]}")
    for line in proc.stdout.splitlines():
        message = json.loads(line)
        if message.get("reason") == "compiler-artifact" and message.get("executable") and message["target"]["name"] == "rlnn":
            return str(message["executable"])
    raise RuntimeError("cargo built rlnn-cli but reported no `rlnn` executable")


def help_text(binary: str, command: list[str]) -> str:
    proc = subprocess.run([binary, *command, "--help"], capture_output=True, text=True, env={**os.environ, "COLUMNS": "100"})
    if proc.returncode != 0:
        raise RuntimeError(f"`rlnn {' '.join(command)} --help` failed: {proc.stderr}")
    return proc.stdout


def subcommands(text: str) -> list[str]:
    """The commands a help page lists under ``Commands:`` (clap's layout), without ``help``."""
    names: list[str] = []
    section = False
    for line in text.splitlines():
        if line.strip() == "Commands:":
            section = True
        elif section and line.startswith("  ") and line.strip():
            name = line.split()[0]
            if name != "help":
                names.append(name)
        elif section and line.strip() and not line.startswith(" "):
            section = False
    return names


def cli_markdown(binary: str) -> str:
    parts = [
        "# Command line\n",
        "Every `rlnn` command's `--help`, as this checkout's binary prints it (generated when the site is built).\n",
    ]

    def page(command: list[str], depth: int) -> None:
        text = help_text(binary, command)
        parts.append(f"{'#' * depth} `rlnn{''.join(' ' + c for c in command)}`\n")
        parts.append(f"```text\n{text.rstrip()}\n```\n")
        for sub in subcommands(text):
            page([*command, sub], min(depth + 1, 4))

    page([], 2)
    return "\n".join(parts)


def on_files(files: Files, config: MkDocsConfig) -> Files:
    files.append(File.generated(config, CLI_PAGE, content=cli_markdown(rlnn_binary())))
    return files


LINK = re.compile(r"\]\((?!https?://|#|mailto:)([^)\s]+)\)")


def on_page_markdown(markdown: str, page: Page, config: MkDocsConfig, files: Files) -> str:
    repo = config.repo_url.rstrip("/") if config.repo_url else None
    if repo is None:
        return markdown
    base = posixpath.dirname(page.file.src_uri)

    def repoint(match: re.Match[str]) -> str:
        target = match.group(1)
        path = posixpath.normpath(posixpath.join("docs", base, target.split("#")[0]))
        if path.startswith("docs/") or not (ROOT / path).exists():
            return match.group(0)
        kind = "tree" if (ROOT / path).is_dir() else "blob"
        return f"]({repo}/{kind}/main/{path})"

    return LINK.sub(repoint, markdown)


ROLE = re.compile(r":(?:py:)?(?:class|func|meth|mod|attr|data|exc|obj):`~?([^`]+)`")


def native_docstring(path: str) -> str | None:
    """The docstring the built extension gives ``rlnn._rlnn.<path>`` (its Rust doc comment), or
    None where the extension is not built or the name has none of its own."""
    try:
        import rlnn._rlnn as native
    except ImportError:
        return None
    target: Any = native
    for part in path.split("."):
        target = getattr(target, part, None)
        if target is None:
            return None
    documented = inspect.isclass(target) or inspect.isroutine(target) or inspect.isdatadescriptor(target)
    return inspect.cleandoc(target.__doc__) if documented and target.__doc__ else None


class Docstrings(griffe.Extension):
    """The native module's names take their docstrings from the built extension (the stub
    ``_rlnn.pyi`` has signatures and at most a line); Sphinx roles in any docstring
    (``:class:`~rlnn.Env```) become plain code spans."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.path.startswith("rlnn._rlnn."):
            doc = native_docstring(obj.path.removeprefix("rlnn._rlnn."))
            if doc is not None:
                obj.docstring = griffe.Docstring(doc, parent=obj)
        if obj.docstring is not None:
            obj.docstring.value = ROLE.sub(r"`\1`", obj.docstring.value)
