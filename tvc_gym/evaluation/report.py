"""Benchmark outputs: the markdown table, the JSON document and the CSV file.

JSON (``to_json``)::

    {"suite": "default", "env": "TvcGym/AttitudeTracking-v0",
     "scenarios": [{"name": ..., "episodes": ..., "seed": ..., "wind": ..., "randomization": ...}],
     "results": [{"agent": "pid", "scenario": "nominal", "episodes": 16,
                  "failure_rate": 0.0, "failure_rate_ci": [0.0, 0.0],
                  "rms_attitude_error_deg": 3.1, "rms_attitude_error_deg_ci": [2.8, 3.4], ...,
                  "failure_reasons": {"attitude_limit": 1}}]}

Values are rounded to 6 significant digits and undefined values are ``null``; nothing depends on
the clock, so the same command writes the same bytes (except the solve times in the ``solver``
entry that an optimizing controller such as ``mpc`` adds to its rows).
"""

from __future__ import annotations

import csv
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from tvc_gym.evaluation.metrics import METRICS

__all__ = ["TABLE_KEYS", "markdown_table", "to_json", "write_csv", "write_json"]

TABLE_KEYS = (
    "failure_rate",
    "rms_attitude_error_deg",
    "cvar_attitude_error_deg",
    "iae_deg_s",
    "rise_time_s",
    "overshoot_pct",
    "settling_time_s",
    "steady_state_error_deg",
    "control_effort",
    "actuator_rate_per_s",
    "saturation_fraction",
)
"""Columns of the markdown table (the JSON and CSV hold every metric)."""

_HEADERS = {m.key: f"{m.header} [{m.unit}]" if m.unit != "-" else m.header for m in METRICS}


def _cell(value: Any, ci: Sequence[Any] | None, key: str) -> str:
    if value is None:
        return "-"
    if key in ("failure_rate", "saturation_fraction", "control_effort"):
        text = f"{value:.2f}"
    elif abs(value) >= 100:
        text = f"{value:.0f}"
    elif abs(value) >= 10:
        text = f"{value:.1f}"
    else:
        text = f"{value:.2f}"
    if ci and ci[0] is not None and ci[1] is not None and ci[0] != ci[1]:
        half = 0.5 * (ci[1] - ci[0])
        text += f" ±{half:.2g}"
    return text


def markdown_table(rows: Sequence[Mapping[str, Any]], keys: Sequence[str] = TABLE_KEYS) -> str:
    """Markdown table: one row per (scenario, agent), means ± half the confidence interval."""
    header = ["scenario", "agent", "n", *(_HEADERS[k] for k in keys)]
    lines = [
        "| " + " | ".join(header) + " |",
        "|" + "|".join("---" for _ in header) + "|",
    ]
    for row in rows:
        cells = [str(row["scenario"]), str(row["agent"]), str(row["episodes"])]
        cells += [_cell(row.get(k), row.get(f"{k}_ci"), k) for k in keys]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def to_json(rows: Sequence[Mapping[str, Any]], suite: Any, agents: Sequence[str]) -> dict[str, Any]:
    """The JSON document (module docstring)."""
    return {
        "suite": suite.name,
        "env": suite.env,
        "agents": list(agents),
        "scenarios": [s.model_dump() for s in suite.scenarios],
        "metrics": suite.metrics.model_dump(),
        "results": [dict(r) for r in rows],
    }


def write_json(path: str | Path, document: Mapping[str, Any]) -> Path:
    """Write the JSON document (sorted keys inside rows kept in metric order)."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(document, indent=2) + "\n", encoding="utf-8")
    return out


def write_csv(path: str | Path, rows: Sequence[Mapping[str, Any]]) -> Path:
    """One line per (agent, scenario): every metric, its interval as ``_ci_low``/``_ci_high``."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    columns = ["agent", "scenario", "episodes"]
    for m in METRICS:
        columns += [m.key, f"{m.key}_ci_low", f"{m.key}_ci_high"]
    with out.open("w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        writer.writerow(columns)
        for row in rows:
            line = [row["agent"], row["scenario"], row["episodes"]]
            for m in METRICS:
                ci = row.get(f"{m.key}_ci") or [None, None]
                line += [_csv(row.get(m.key)), _csv(ci[0]), _csv(ci[1])]
            writer.writerow(line)
    return out


def _csv(value: Any) -> str:
    return "" if value is None else repr(value)
