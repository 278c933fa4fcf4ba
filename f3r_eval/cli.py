"""Command-line helpers shared by every command (validation, the agents' modules, the benchmark and
training): a parser whose errors are one line with exit status 2, and option types that name their
accepted range."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

__all__ = ["ArgumentParser", "int_in", "float_in", "fail", "check_output_file"]


class ArgumentParser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` whose errors are one line, ``prog: error: ... (see --help)``,
    with exit status 2 (no usage block)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def _in_range(kind: type, noun: str, low: float, high: float):
    """An argparse ``type``: a finite ``kind`` in [low, high]; the message names the range."""

    bounds = f"[{low}, {high}]" if kind is int else f"[{low:g}, {high:g}]"

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {noun} in {bounds}, got {text!r}") from None
        if not (math.isfinite(value) and low <= value <= high):
            raise argparse.ArgumentTypeError(f"must be in {bounds}, got {text}")
        return value

    parse.__name__ = noun.split()[-1]  # what argparse calls the value in its own messages
    return parse


def int_in(low: int, high: int):
    """An argparse ``type``: an integer in [low, high]."""
    return _in_range(int, "an integer", low, high)


def float_in(low: float, high: float):
    """An argparse ``type``: a finite number in [low, high]."""
    return _in_range(float, "a number", low, high)


def fail(prog: str, message: str) -> int:
    """Print ``prog: error: message`` on stderr; returns 2 (the exit status)."""
    print(f"{prog}: error: {message}", file=sys.stderr)
    return 2


def check_output_file(option: str, path: str | Path) -> Path:
    """``path`` as a file a command may write at its end, checked before it starts: its folder
    must exist and ``path`` must not be a folder. ValueError naming ``option`` otherwise."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{option} {path} is a folder; give a file name")
    parent = path.parent
    if not parent.is_dir():
        raise ValueError(f"{option} {path}: the folder {parent} does not exist")
    return path
