"""Log rollouts to rerun: the vehicle in 3D beside every signal, one entity subtree per agent.

Whole rollouts go out column by column (``rr.send_columns``: one call per entity, not one
``rr.log`` per step), so logging costs microseconds per step (``benchmarks/bench_viz.py``). The
entity layout and the default blueprint are in ``tvc_gym.viz.blueprint``.

3D scene: the world is NED (``rr.ViewCoordinates.FRD`` at the root: x north, y east, z down). The
vehicle entity carries the CG position and ``q_body_to_ned`` (rerun's ``Transform3D`` maps child
to parent, exactly what body -> NED is), so the body mesh, canards and thrust arrow live in body
FRD axes. The thrust arrow is the force on the vehicle: direction ``u`` from the achieved gimbal
angles (``tvc_gym.physics.tvc.thrust_direction``), length ``thrust_n * thrust_scale_m_per_n``,
drawn from behind so that its tip touches the gimbal pivot. The wind arrow comes from upwind and
ends at the CG (length ``|wind| * wind_scale_s``). The reference attitude is a wireframe ghost at
the CG.

Example:
    >>> rollouts = {"open_loop": rollout}                  # tvc_gym.viz.rollout.Rollout
    >>> save_rollouts("results/demo.rrd", rollouts)        # then: rerun results/demo.rrd
"""

from __future__ import annotations

import re
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from tvc_gym.physics.tvc import thrust_force_moment
from tvc_gym.viz.blueprint import (
    SECONDARY,
    SERIES,
    default_blueprint,
    series_colors,
    series_lines,
)
from tvc_gym.viz.geometry import (
    PLANFORM_TRIANGLES,
    body_mesh,
    body_outline,
    canard_hinges,
    canard_planforms,
    canard_rotations,
    vertex_normals,
)
from tvc_gym.viz.rollout import Rollout

BODY_COLOR = (200, 205, 215)
"""Body colour of a single agent (overlays use the agent's palette colour)."""

_ANGLE = {"euler_rad", "reference_euler_rad", "estimated_euler_rad", "omega_body",
          "gimbal_command_rad", "gimbal_rad", "canard_command_rad", "canard_rad"}  # fmt: skip


def agent_prefix(name: str) -> str:
    """Entity prefix of an agent: ``agents/<name>``, other than ``[A-Za-z0-9_.-]`` -> ``_``."""
    return "agents/" + (re.sub(r"[^\w.\-]", "_", str(name), flags=re.ASCII) or "_")


def _xyzw(q: np.ndarray) -> np.ndarray:
    """Scalar-first (w, x, y, z) -> rerun's (x, y, z, w)."""
    return np.ascontiguousarray(q[..., [1, 2, 3, 0]])


def _finite_rows(rollout: Rollout, i: int) -> int:
    """Valid rows of vehicle i: its length, cut at the first non-finite pose (a divergence)."""
    n = int(rollout.lengths[i])
    pose = np.concatenate(
        [rollout.position_ned[:n, i], rollout.q_body_to_ned[:n, i],
         rollout.gimbal_rad[:n, i], rollout.thrust_n[:n, i, None]], axis=1,
    )  # fmt: skip
    bad = np.flatnonzero(~np.all(np.isfinite(pose), axis=1))
    return int(bad[0]) if bad.size else n


def _scalars(values: np.ndarray) -> rr.ComponentColumnList:
    """Scalars column of ``(n, k)`` values: k series, one row per time."""
    n, k = values.shape
    columns = rr.Scalars.columns(scalars=np.ascontiguousarray(values, np.float64).reshape(-1))
    return columns.partition(np.full(n, k)) if k > 1 else columns


def _series_values(rollout: Rollout, name: str, field: str) -> np.ndarray | None:
    """(T, N, k) values of a series, angles in degrees, or None if the rollout lacks it."""
    if name == "alpha_beta_deg":
        return np.degrees(np.stack([rollout.alpha_rad, rollout.beta_rad], axis=-1))
    value = getattr(rollout, field)
    if value is None:
        return None
    value = value[..., None] if value.ndim == 2 else value
    return np.degrees(value) if field in _ANGLE else value


def log_rollout(
    rollout: Rollout,
    *,
    recording: rr.RecordingStream | None = None,
    entity_prefix: str = "agents/agent",
    color: Sequence[int] | None = None,
    label: str | None = None,
    vehicles: Sequence[int] | None = None,
    start: int = 0,
    log_static: bool = True,
    time_offset_s: float = 0.0,
    step_offset: int = 0,
    thrust_scale_m_per_n: float = 0.01,
    wind_scale_s: float = 0.1,
) -> None:
    """Log a rollout (all its vehicles) under one agent's entity subtree.

    Args:
        rollout: The rollout; vehicle ``i`` logs its first ``lengths[i]`` finite rows.
        recording: Target stream (default: rerun's current recording).
        entity_prefix: The agent's subtree, ``agents/<name>`` (see ``agent_prefix``).
        color: The agent's RGB colour (overlays); None: one agent, components in palette colours.
        label: Legend prefix (default: the last part of ``entity_prefix``; ``[i]`` is appended
            for batches).
        vehicles: Vehicle indices to log (default: all).
        start: First row to log (incremental logging of a growing rollout).
        log_static: Also log the static parts (meshes, series styles, view coordinates).
        time_offset_s: Added to ``time_s`` on the ``time`` timeline (consecutive episodes).
        step_offset: Added to the row index on the ``step`` timeline.
        thrust_scale_m_per_n: Thrust arrow length per newton [m/N].
        wind_scale_s: Wind arrow length per m/s [s].
    """
    prefix = entity_prefix.strip("/")
    label = prefix.rsplit("/", 1)[-1] if label is None else label
    batch = rollout.num_vehicles > 1
    indices = range(rollout.num_vehicles) if vehicles is None else vehicles
    if log_static:
        rr.log("/", rr.ViewCoordinates.FRD, static=True, recording=recording)
    series = [(name, _series_values(rollout, name, f), legend) for name, f, legend in SERIES]
    terms = {k: v[..., None] for k, v in rollout.reward_terms.items()}
    for i in indices:
        n = _finite_rows(rollout, i)
        vlabel = f"{label}[{i}]" if batch else label
        if log_static:
            _log_static_vehicle(rollout, i, prefix, color, recording)
        trajectory = rr.LineStrips3D(
            [rollout.position_ned[:n, i]], radii=0.01, colors=[color or (90, 160, 230)]
        )
        rr.log(f"{prefix}/trajectory_{i}", trajectory, static=True, recording=recording)
        if n <= start:
            continue
        rows = slice(start, n)
        times = [
            rr.TimeColumn("time", duration=rollout.time_s[rows] + time_offset_s),
            rr.TimeColumn("step", sequence=np.arange(start, n) + step_offset),
        ]
        _log_pose(rollout, i, rows, prefix, times, recording, thrust_scale_m_per_n, wind_scale_s)
        for name, values, legend in series:
            if values is None:
                continue
            path = f"{prefix}/series/{name}/vehicle_{i}"
            if log_static:
                secondary = name in SECONDARY
                colors = series_colors(len(legend), color, secondary)
                style = series_lines(legend, colors, secondary, vlabel)
                rr.log(path, style, static=True, recording=recording)
            rr.send_columns(path, times, _scalars(values[rows, i]), recording=recording)
        term_colors = series_colors(len(terms), color, False)  # one colour per term
        for (term, values), term_color in zip(terms.items(), term_colors, strict=True):
            path = f"{prefix}/series/reward/{term}/vehicle_{i}"
            if log_static:
                style = series_lines((term,), (term_color,), False, vlabel)
                rr.log(path, style, static=True, recording=recording)
            rr.send_columns(path, times, _scalars(values[rows, i]), recording=recording)


def _log_static_vehicle(rollout: Rollout, i: int, prefix: str, color, recording) -> None:
    """Body and canard meshes and the reference ghost (static, body axes)."""
    geometry = rollout.geometry
    base = f"{prefix}/vehicle_{i}"
    vertices, triangles = body_mesh(geometry)
    body = rr.Mesh3D(
        vertex_positions=vertices,
        triangle_indices=triangles,
        vertex_normals=vertex_normals(vertices, triangles),
        albedo_factor=color or BODY_COLOR,
    )
    rr.log(f"{base}/body", body, static=True, recording=recording)
    for j, planform in enumerate(canard_planforms(geometry)):
        canard = rr.Mesh3D(
            vertex_positions=planform,
            triangle_indices=PLANFORM_TRIANGLES,
            albedo_factor=(230, 80, 60) if j == 0 else (60, 60, 70),  # canard 0 (top) marked
            face_rendering="DoubleSided",
        )
        rr.log(f"{base}/canard_{j}", canard, static=True, recording=recording)
    thrust_style = rr.Arrows3D.from_fields(colors=[(255, 140, 0)], radii=[0.012])
    rr.log(f"{base}/thrust", thrust_style, static=True, recording=recording)
    wind_style = rr.Arrows3D.from_fields(colors=[(80, 200, 255)], radii=[0.01])
    rr.log(f"{prefix}/wind_{i}", wind_style, static=True, recording=recording)
    if rollout.reference_q_body_to_ned is not None:
        ghost = rr.LineStrips3D(body_outline(geometry), radii=0.003, colors=[(120, 255, 120)])
        rr.log(f"{prefix}/reference_{i}/outline", ghost, static=True, recording=recording)


def _log_pose(
    rollout: Rollout, i: int, rows: slice, prefix: str, times, recording,
    thrust_scale: float, wind_scale: float,
) -> None:  # fmt: skip
    """Time-varying 3D entities of vehicle i over ``rows``."""
    geometry = rollout.geometry
    base = f"{prefix}/vehicle_{i}"
    n = rows.stop - rows.start
    position = rollout.position_ned[rows, i]
    quaternion = _xyzw(rollout.q_body_to_ned[rows, i])
    pose = rr.Transform3D.columns(translation=position, quaternion=quaternion)
    rr.send_columns(base, times, pose, recording=recording)
    points, _ = canard_hinges(geometry)
    rotations = _xyzw(canard_rotations(np.nan_to_num(rollout.canard_rad[rows, i])))  # (n, 4, 4)
    for j in range(points.shape[0]):
        hinge = rr.Transform3D.columns(
            translation=np.broadcast_to(points[j], (n, 3)), quaternion=rotations[:, j]
        )
        rr.send_columns(f"{base}/canard_{j}", times, hinge, recording=recording)
    gimbal = rollout.gimbal_rad[rows, i]
    direction, _ = thrust_force_moment(
        1.0, gimbal[:, 0], gimbal[:, 1], geometry.pivot_body_m, geometry.gimbal_order
    )
    vector = direction * (rollout.thrust_n[rows, i, None] * thrust_scale)
    arrows = rr.Arrows3D.columns(vectors=vector, origins=geometry.pivot_body_m - vector)
    rr.send_columns(f"{base}/thrust", times, arrows, recording=recording)
    wind = np.nan_to_num(rollout.wind_ned_m_s[rows, i]) * wind_scale
    rr.send_columns(
        f"{prefix}/wind_{i}", times, rr.Arrows3D.columns(vectors=wind, origins=position - wind),
        recording=recording,
    )  # fmt: skip
    if rollout.reference_q_body_to_ned is not None:
        q_ref = rollout.reference_q_body_to_ned[rows, i]
        ok = np.all(np.isfinite(q_ref), axis=1)
        q_ref = np.where(ok[:, None], q_ref, rollout.q_body_to_ned[rows, i])
        ghost = rr.Transform3D.columns(translation=position, quaternion=_xyzw(q_ref))
        rr.send_columns(f"{prefix}/reference_{i}", times, ghost, recording=recording)


def new_recording(application_id: str, recording_id: str | None) -> rr.RecordingStream:
    """A fresh recording stream (distinct recordings need distinct ids within a process)."""
    return rr.RecordingStream(application_id, recording_id=recording_id or uuid.uuid4())


def log_all(rollouts: Mapping[str, Rollout], recording, **kwargs: Any) -> list[str]:
    """Log every rollout into ``recording`` under its agent prefix; returns the prefixes.

    Raises:
        ValueError: two names that sanitize to the same prefix (``agent_prefix``).
    """
    from tvc_gym.viz.blueprint import PALETTE

    prefixes = [agent_prefix(name) for name in rollouts]
    if len(set(prefixes)) != len(prefixes):
        raise ValueError(f"agent names {list(rollouts)} collide as entity paths ({prefixes})")
    overlay = len(rollouts) > 1
    kwargs.setdefault("label", None if overlay else "")  # one agent: legends name signals only
    for k, (prefix, rollout) in enumerate(zip(prefixes, rollouts.values(), strict=True)):
        color = PALETTE[k % len(PALETTE)] if overlay else None
        log_rollout(rollout, recording=recording, entity_prefix=prefix, color=color, **kwargs)
    return prefixes


def panels_for(rollouts: Mapping[str, Rollout]) -> list[str]:
    """Titles of the ``PANELS`` worth showing: reward and estimate panels only with such data."""
    from tvc_gym.viz.blueprint import PANELS

    values = list(rollouts.values())
    skip = set()
    if not any(r.reward_terms for r in values):
        skip.add("Reward terms")
    if all(r.estimated_q_body_to_ned is None for r in values):
        skip.add("True vs estimated attitude [deg]")
    return [title for title, _ in PANELS if title not in skip]


def blueprint_for(rollouts: Mapping[str, Rollout]) -> Any:
    """Default blueprint for these agents (``panels_for``), the 3D camera on the first vehicle.

    The camera looks at the first agent's first vehicle where its rollout ends (the viewer opens
    at the end of the timeline), from behind-left and above, and follows it.
    """
    values = list(rollouts.values())
    eye = target = None
    if values:
        target = values[0].position_ned[max(_finite_rows(values[0], 0) - 1, 0), 0]
        eye = target + np.array([-2.0, -2.5, -1.0])
    return default_blueprint(
        [agent_prefix(n) for n in rollouts],
        panels=panels_for(rollouts),
        eye_position_ned=eye,
        look_target_ned=target,
    )


def save_rollouts(
    path_rrd: str | Path,
    rollouts: Mapping[str, Rollout],
    *,
    blueprint: bool = True,
    application_id: str = "tvc_gym",
    recording_id: str | None = None,
    **kwargs: Any,
) -> Path:
    """Write agents' rollouts to one ``.rrd`` file, each under ``agents/<name>``.

    Args:
        path_rrd: Output file (parent folders are created).
        rollouts: Agent name -> rollout (same seeded episodes overlay in every view).
        blueprint: Embed the default blueprint (``tvc_gym.viz.blueprint.default_blueprint``).
        application_id: rerun application id (blueprints are stored per application).
        recording_id: Fixed recording id (default: a fresh UUID).
        **kwargs: Passed to ``log_rollout`` (``thrust_scale_m_per_n``, ``wind_scale_s``, ...).

    Returns:
        The written path. Open it with ``rerun FILE.rrd`` (``.venv/bin/rerun``).
    """
    path = Path(path_rrd)
    path.parent.mkdir(parents=True, exist_ok=True)
    recording = new_recording(application_id, recording_id)
    recording.save(path, default_blueprint=blueprint_for(rollouts) if blueprint else None)
    log_all(rollouts, recording, **kwargs)
    recording.flush()
    recording.disconnect()
    return path


def stream_rollouts(
    rollouts: Mapping[str, Rollout],
    *,
    url: str | None = None,
    spawn: bool = True,
    blueprint: bool = True,
    application_id: str = "tvc_gym",
    **kwargs: Any,
) -> rr.RecordingStream:
    """Send agents' rollouts to a live viewer.

    Args:
        rollouts: Agent name -> rollout.
        url: Viewer to connect to (``rerun+http://127.0.0.1:9876/proxy``); None: ``spawn``.
        spawn: Start a native viewer process if ``url`` is None (needs a display).
        blueprint: Send the default blueprint.
        application_id: rerun application id.
        **kwargs: Passed to ``log_rollout``.

    Returns:
        The recording stream (keep it alive until the data is sent; ``flush()``).
    """
    recording = new_recording(application_id, None)
    bp = blueprint_for(rollouts) if blueprint else None
    if url is not None:
        recording.connect_grpc(url, default_blueprint=bp)
    elif spawn:
        recording.spawn(default_blueprint=bp)
    log_all(rollouts, recording, **kwargs)
    recording.flush()
    return recording
