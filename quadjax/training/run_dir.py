"""Where a run directory keeps each seed's files (a multi-seed run has one ``seed_<s>/`` folder per seed)."""

from __future__ import annotations

from pathlib import Path


def seed_dir(run_dir: Path, seed: int) -> Path:
    """Where seed ``seed`` of a multi-seed run keeps its metrics, checkpoint and policy."""
    return Path(run_dir) / f"seed_{seed}"


def seeds_in(run_dir: Path) -> list[int]:
    """The seeds of a multi-seed run directory (empty for a single-seed run)."""
    return sorted(int(p.name[5:]) for p in Path(run_dir).glob("seed_*") if p.name[5:].isdigit())
