"""bench/report.py's write_section, which bench/learning.py and bench/nav_learning.py keep their
docs/BENCHMARKS.md sections with: a rerun replaces its own section and nothing else."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

import learning  # noqa: E402
import nav_learning  # noqa: E402
from report import write_section  # noqa: E402

BEGIN, END = "<!-- bench:x:start -->", "<!-- bench:x:end -->"
BLOCK = f"{BEGIN}\n## New\n\nnumbers\n{END}"


def test_a_section_between_its_markers_is_replaced_and_the_rest_kept(tmp_path: Path) -> None:
    out = tmp_path / "BENCHMARKS.md"
    out.write_text(f"# Benchmarks\n\nkept\n\n{BEGIN}\nold\nlines\n{END}\n\nkept too\n")
    write_section(out, BLOCK, BEGIN, END)
    assert out.read_text() == f"# Benchmarks\n\nkept\n\n{BLOCK}\n\nkept too\n"


def test_a_file_without_the_markers_gets_the_section_at_its_end(tmp_path: Path) -> None:
    out = tmp_path / "BENCHMARKS.md"
    out.write_text("# Benchmarks\n\nkept\n\n\n")
    write_section(out, BLOCK, BEGIN, END)
    assert out.read_text() == f"# Benchmarks\n\nkept\n\n{BLOCK}\n"


def test_a_missing_file_is_written_with_the_section_alone(tmp_path: Path) -> None:
    out = tmp_path / "BENCHMARKS.md"
    write_section(out, BLOCK, BEGIN, END)
    assert out.read_text() == f"{BLOCK}\n"


def test_the_learning_benchmarks_write_their_sections_with_it() -> None:
    assert learning.write_section is write_section and nav_learning.write_section is write_section
