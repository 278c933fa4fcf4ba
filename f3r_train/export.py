"""Shipping a trained policy: ``--export`` copies a run's model and statistics to a ``.zip`` path
(``agents/policies/ppo_floating3r.zip`` for the shipped policy) and merges the run's information
into the JSON beside it.

The three files (statistics, JSON, model) are one set, written through
:func:`f3r_eval.files.replacing_together`, the model last: a crash leaves the previous policy with
its own statistics and description, or the new one with its own, never a mixture. The JSON keeps
the entries that ``python -m agents.ppo --document`` wrote there (they describe the previous
policy until it is rerun).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

from agents.ppo import vecnormalize_path
from f3r_eval.files import replacing_together

__all__ = ["export_policy", "document_path"]


def document_path(export: str | Path) -> Path:
    """The JSON describing the exported policy at ``export`` (``<stem>.json`` beside it)."""
    return Path(export).with_suffix(".json")


def export_policy(model_path: str | Path, info: dict[str, Any], export: str | Path) -> list[str]:
    """The model at ``model_path`` and its statistics copied to ``export`` and ``info`` merged into
    the JSON beside it, as one set; returns the JSON's entries kept from before (sorted)."""
    model_path, export = Path(model_path), Path(export)
    norm = vecnormalize_path(model_path)
    document = document_path(export)
    merged: dict[str, Any] = {}
    if document.exists():
        try:
            merged = json.loads(document.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError):
            merged = {}
        if not isinstance(merged, dict):
            merged = {}
    kept = sorted(set(merged) - set(info))
    merged.update(info)
    with replacing_together([vecnormalize_path(export), document, export]) as (tmp_norm, tmp_document, tmp_model):
        if norm.exists():
            shutil.copyfile(norm, tmp_norm)
        else:
            tmp_norm.unlink()  # no stale statistics beside the new model
        tmp_document.write_text(json.dumps(merged, indent=2) + "\n")
        shutil.copyfile(model_path, tmp_model)
    return kept
