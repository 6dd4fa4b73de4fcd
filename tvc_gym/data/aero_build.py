"""Build the aerodynamic coefficient tables of the presets: ``python -m tvc_gym.data.aero_build``.

Two table sets, on ``alpha = 0, 1, ..., 90 deg`` and ``MACH_GRID``, about the preset's nominal CG
(``mass.cg_station_m[0]``), coefficient meanings and signs of ``tvc_gym.physics.aero``:

- ``tvc_av_estimated``: first principles only (``tvc_gym.data.aero_estimates``): Jorgensen body,
  Barrowman canards (saturating beyond ``CANARD_SATURATION_DEG``), friction + base drag.
- ``tvc_av``: the paper's wind-tunnel CL, CD at 5 and 10 deg (Tables 6, 7; 10 m/s) reproduced
  exactly by two-term Jorgensen-form fits of CN and CA; above 10 deg CN blends (C2 smoothstep up
  to ``BLEND_END_DEG``) into the first-principles CN, which is all that is known there; a fixed
  centre of pressure ``PAPER_STATIC_MARGIN_CAL`` calibres aft of the CG (the paper reports the
  longitudinal motion stable, Cm falling with alpha, Fig. 15); canard and damping derivatives
  from the estimates (the paper is silent).

``--check`` rebuilds in memory and exits 1 if a shipped table file differs by more than
``REBUILD_RTOL`` of each coefficient's largest magnitude (text and every other number exactly).
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tvc_gym.data import aero_estimates as est
from tvc_gym.data import vehicles_dir
from tvc_gym.physics import aero
from tvc_gym.physics.atmosphere import A0

ALPHA_DEG = np.arange(0.0, 91.0)
WIND_TUNNEL_SPEED_M_S = 10.0  # paper sec. 4.4.5, Tables 6-7
WIND_TUNNEL_MACH = WIND_TUNNEL_SPEED_M_S / A0
MACH_GRID = np.array([0.0, WIND_TUNNEL_MACH, 0.05, 0.1, 0.15, 0.2, 0.3])
"""Mach nodes; the wind-tunnel Mach is a node so that interpolation reproduces Tables 6-7."""

PAPER_POINTS = ((5.0, 0.491, 0.201), (10.0, 0.981, 0.31))  # (alpha deg, CL, CD): Tables 6, 7
# tvc_av's centre of pressure, calibres aft of the CG: the paper reports stability but gives no Cm
# value; 1 calibre is the low end of the usual 1-2 calibre margin, the least stability consistent
# with the paper (and gentle next to tvc_av_estimated's -2.65).
PAPER_STATIC_MARGIN_CAL = 1.0
# tvc_av's CN: the fit up to the last measured point, the first-principles CN from 40 deg, where
# the canards are saturated and the body crossflow dominates; 40 (not 30) keeps dCN/dalpha of the
# blend below 23 /rad (first principles peak at 16 /rad).
BLEND_START_DEG = 10.0
BLEND_END_DEG = 40.0
CANARD_SATURATION_DEG = 17.5  # local incidence at which the canard force saturates (brief: 15-20)
PRESETS = {"tvc_av": "paper", "tvc_av_estimated": "estimated"}
ELEMENTARY_ULP = 16.0
"""Bound on the disagreement, in ulp, of numpy's ``sin``/``cos``/``log``/``**`` between machines.

numpy dispatches them by CPU (its SIMD kernels on AVX-512, the scalar libm elsewhere), and
LAPACK's kernels (the 2x2 fits, condition number < 100) differ by CPU too: a fresh build on
another machine differs from the shipped files in the last bits. The canard derivative is a
central difference of step ``h = aero_estimates.DIFFERENCE_STEP_RAD``, which divides a ``k``-ulp
error of ``c_n`` (``|c_n| / slope <= 1``) by ``h``: ``k eps / h`` of the coefficient's scale.
"""
REBUILD_RTOL = ELEMENTARY_ULP * np.finfo(float).eps / est.DIFFERENCE_STEP_RAD  # 3.6e-9
"""Agreement of two builds, relative to each coefficient's largest magnitude: the conditioning of
the build (``ELEMENTARY_ULP``); measured 1.3e-11 between numpy's AVX-512 and scalar paths."""


@dataclass(frozen=True)
class Airframe:
    """Geometry (SI, radians) and the moment reference station of one preset."""

    name: str
    table_file: str
    body_length_m: float
    body_diameter_m: float
    nose_length_m: float
    nose_shape: str
    canard_count: int
    canard_root_chord_m: float
    canard_tip_chord_m: float
    canard_semi_span_m: float
    canard_leading_edge_station_m: float
    canard_leading_edge_sweep_rad: float
    canard_thickness_ratio: float
    reference_station_m: float

    @classmethod
    def from_mapping(cls, data: dict) -> Airframe:
        """From a parsed vehicle document (plain numbers; see ``load_airframe``)."""
        g, c = data["geometry"], data["geometry"]["canard"]
        return cls(
            name=data["name"],
            table_file=data.get("aerodynamics", {}).get("table_file", f"{data['name']}_aero.yaml"),
            body_length_m=float(g["body_length_m"]),
            body_diameter_m=float(g["body_diameter_m"]),
            nose_length_m=float(g["nose_length_m"]),
            nose_shape=str(g["nose_shape"]),
            canard_count=int(c["count"]),
            canard_root_chord_m=float(c["root_chord_m"]),
            canard_tip_chord_m=float(c["tip_chord_m"]),
            canard_semi_span_m=float(c["semi_span_m"]),
            canard_leading_edge_station_m=float(c["leading_edge_station_m"]),
            canard_leading_edge_sweep_rad=math.radians(float(c["leading_edge_sweep_deg"])),
            canard_thickness_ratio=float(c["thickness_ratio"]),
            reference_station_m=float(data["mass"]["cg_station_m"][0]),
        )


def _unwrap(node):
    """Replace every ``{value, source}`` wrapper by its value (plain YAML fallback)."""
    if isinstance(node, dict):
        if "value" in node and set(node) <= {"value", "source"}:
            return _unwrap(node["value"])
        return {k: _unwrap(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_unwrap(v) for v in node]
    return node


def load_airframe(path: Path) -> Airframe:
    """Read a vehicle file with ``tvc_gym.config.vehicle`` (validated), else plain YAML."""
    try:
        from tvc_gym.config.vehicle import VehicleConfig
    except ImportError:  # the schema module is optional for this builder
        import yaml

        return Airframe.from_mapping(_unwrap(yaml.safe_load(Path(path).read_text())))
    cfg = VehicleConfig.from_yaml(path)
    return Airframe.from_mapping(
        {
            "name": cfg.name,
            "geometry": cfg.geometry.model_dump(),
            "mass": cfg.mass.model_dump(),
            "aerodynamics": cfg.aerodynamics.model_dump(),
        }
    )


def smootherstep(x, x0: float, x1: float):
    """C2 step, 0 below ``x0``, 1 above ``x1``: ``6t^5 - 15t^4 + 10t^3``."""
    t = np.clip((np.asarray(x, dtype=float) - x0) / (x1 - x0), 0.0, 1.0)
    return t**3 * (10.0 - 15.0 * t + 6.0 * t * t)


def components(af: Airframe, alpha: np.ndarray, mach: np.ndarray) -> dict:
    """First-principles terms on the (alpha, Mach) grid, each an (NA, NM) array or a scalar."""
    a = np.asarray(alpha, dtype=float)[:, None]
    m = np.asarray(mach, dtype=float)[None, :]
    d, r = af.body_diameter_m, 0.5 * af.body_diameter_m
    s_ref, x_ref = math.pi * r * r, af.reference_station_m
    body = est.body_integrals(af.body_length_m, d, af.nose_length_m, af.nose_shape, x_ref)
    eta = float(est.jorgensen_eta(af.body_length_m / d))
    cdc = est.crossflow_drag_coefficient(m * np.sin(a))
    pot, cross = est.body_normal_force(a, body["base_area"], body["planform_area"], s_ref, eta, cdc)
    x_pot = est.potential_center_station(af.body_length_m, body["volume"], body["base_area"])
    x_cf = body["planform_centroid"]

    cr, ct, span = af.canard_root_chord_m, af.canard_tip_chord_m, af.canard_semi_span_m
    fin = est.fin_planform(cr, ct, span, af.canard_leading_edge_sweep_rad)
    cna1 = est.fin_normal_force_slope(cr, ct, span, af.canard_leading_edge_sweep_rad, s_ref, m)
    k_fb = est.fin_body_interference(r, span)
    slope = k_fb * cna1 * s_ref / fin["area"]  # on one panel's area, interference included
    sat = math.radians(CANARD_SATURATION_DEG)
    c_n, w_plate = est.canard_panel_normal_force(a, slope, sat)
    eff, eff_rate = est.canard_effectiveness(a, slope, sat)
    x_le = af.canard_leading_edge_station_m
    x_cp_fin = x_le + est.fin_center_of_pressure(cr, ct, fin["tip_le_offset"])
    x_plate = x_le + est.fin_area_centroid(cr, ct, fin["tip_le_offset"])
    x_canard = x_cp_fin + w_plate * (x_plate - x_cp_fin)
    cn_canard = 2.0 * fin["area"] / s_ref * c_n  # the pair normal to the incidence plane
    n = af.canard_count
    tau = (span + r) / r
    k_f, k_d = est.roll_forcing_interference(tau), est.roll_damping_interference(tau, fin["taper"])
    cl_delta = est.roll_forcing_coefficient(cna1, n, fin["y_mac"], r, d, k_f)
    lam = est.roll_geometry_integral(cr, ct, span, r)
    clp = est.roll_damping_coefficient(cna1, n, fin["area"], lam, s_ref, d, k_d)
    cn_delta = 2.0 * k_fb * cna1  # two panels per plane, per radian of effective deflection

    speed = np.maximum(m, WIND_TUNNEL_MACH) * A0  # friction held below 10 m/s (Re -> 0 at rest)
    mac = 2.0 / 3.0 * (cr + ct - cr * ct / (cr + ct))
    cf_body = est.turbulent_skin_friction(speed * af.body_length_m / est.NU0_M2_S)
    cf_fins = est.turbulent_skin_friction(speed * mac / est.NU0_M2_S)
    ca0 = (
        cf_body * est.body_form_factor(af.body_length_m / d) * body["wetted_area"] / s_ref
        + cf_fins * est.fin_form_factor(af.canard_thickness_ratio) * 2.0 * n * fin["area"] / s_ref
        + est.BASE_DRAG_SUBSONIC * body["base_area"] / s_ref
    )

    cmq_points = (
        est.point_force_pitch_damping(2.0 * body["base_area"] / s_ref, x_pot, x_ref, d)
        + est.point_force_pitch_damping(cn_delta, x_cp_fin, x_ref, d) * eff_rate
    )
    cmq_cross = est.crossflow_pitch_damping(a, eta, cdc, body["radius_arm2"], s_ref, d)
    return {
        "cn_pot": pot,
        "cn_cross": cross,
        "cn_canard": cn_canard,
        "cm_pot": pot * (x_ref - x_pot) / d,
        "cm_cross": cross * (x_ref - x_cf) / d,
        "cm_canard": cn_canard * (x_ref - x_canard) / d,
        "ward": body["base_area"] / s_ref * np.sin(2.0 * a) * np.sin(0.5 * a),
        "ca0": ca0 + 0.0 * a,
        "cn_delta": cn_delta * eff,
        "cm_delta": cn_delta * eff * (x_ref - x_cp_fin) / d,
        "cl_delta": cl_delta * eff,
        "clp": clp * eff_rate,
        "cmq_points": cmq_points + 0.0 * a,
        "cmq_cross": cmq_cross + 0.0 * m,
        "crossflow_strength": eta * cdc * body["planform_area"] / s_ref + 0.0 * a,
        "beta": est.prandtl_glauert_beta(m) + 0.0 * a,
        "x_pot": x_pot,
        "x_cf": x_cf,
        "x_cp_fin": x_cp_fin,
        "eta": eta,
        "k_fb": k_fb,
    }


def paper_fit() -> dict:
    """Exact two-term fits through the paper's points, in the body axes.

    ``CN = a sin 2a cos(a/2) + b sin^2 a`` and ``CA = c0 cos^2 a - k sin 2a sin(a/2)`` (the
    Jorgensen potential + crossflow form and ``CA0 cos^2`` with the axial, Ward-direction share of
    the potential force), from ``CN = CL cos a + CD sin a``, ``CA = CD cos a - CL sin a``.
    """
    al = np.radians([p[0] for p in PAPER_POINTS])
    cl, cd = np.array([p[1] for p in PAPER_POINTS]), np.array([p[2] for p in PAPER_POINTS])
    cn, ca = cl * np.cos(al) + cd * np.sin(al), cd * np.cos(al) - cl * np.sin(al)
    a_b = np.linalg.solve(np.column_stack([np.sin(2 * al) * np.cos(al / 2), np.sin(al) ** 2]), cn)
    c_k = np.linalg.solve(np.column_stack([np.cos(al) ** 2, -np.sin(2 * al) * np.sin(al / 2)]), ca)
    return {"a": float(a_b[0]), "b": float(a_b[1]), "ca0": float(c_k[0]), "k": float(c_k[1])}


def build(af: Airframe, model: str, alpha_rad=None, mach=MACH_GRID):
    """Coefficients ``(NUM_COEFFICIENTS, NA, NM)``, a source per coefficient, the method line.

    Args:
        af: The airframe.
        model: ``"paper"`` (tvc_av) or ``"estimated"`` (tvc_av_estimated).
        alpha_rad: (NA,) total angles of attack [rad]; default the table grid ``ALPHA_DEG``.
        mach: (NM,) Mach numbers, ``WIND_TUNNEL_MACH`` at index 1.
    """
    alpha = np.radians(ALPHA_DEG) if alpha_rad is None else np.asarray(alpha_rad, dtype=float)
    mach = np.asarray(mach, dtype=float)
    c = components(af, alpha, mach)
    a = alpha[:, None]
    out = np.empty((aero.NUM_COEFFICIENTS, alpha.size, mach.size))
    cn_est = c["cn_pot"] + c["cn_cross"] + c["cn_canard"]
    canard_src = (
        f"Barrowman/Diederich canards, K_fb = {c['k_fb']:.4f}, 2 panels per plane, "
        "times the incidence-averaged effectiveness aero_estimates.canard_effectiveness"
    )
    sources = {
        "Cl_delta": "Barrowman roll forcing K_f n (y_mac + r) CNa1 / d (RocketPy roll_parameters)"
        " x effectiveness",
        "Clp": "strip-theory roll damping -2 K_d n (CNa1 S/A_f) Lambda / (S d^2) x rate "
        "effectiveness (flat-plate drag damping when stalled)",
        "CN_delta": canard_src,
        "Cm_delta": canard_src + ", at the Barrowman centre of pressure",
    }
    if model == "estimated":
        out[aero.CA] = c["ca0"] * np.cos(a) ** 2 - c["ward"]
        out[aero.CN] = cn_est
        out[aero.CM] = c["cm_pot"] + c["cm_cross"] + c["cm_canard"]
        out[aero.CMQ] = c["cmq_points"] + c["cmq_cross"]
        method = (
            "first principles: Jorgensen body (TR R-474) + Barrowman canards (saturating at "
            f"{CANARD_SATURATION_DEG} deg) + turbulent friction and base drag"
        )
        sources.update(
            {
                "CA": "CA0 cos^2 a - (S_b/S) sin 2a sin(a/2); CA0: turbulent friction (Hoerner "
                "form factors) of body and canards + MIL-HDBK-762 base drag 0.159",
                "CN": f"Jorgensen body (eta = {c['eta']:.4f}, C_dc = 1.2) + saturating Barrowman "
                "canards",
                "Cm": "Jorgensen body (potential part at l - V/S_b, crossflow at the planform "
                "centroid) + canards at the Barrowman cp (panel centroid when stalled)",
                "Cmq": "point forces -2 CNa (l/d)^2 of nose and canards + body crossflow damping",
            }
        )
    else:
        fit = paper_fit()
        beta_wt = float(est.prandtl_glauert_beta(WIND_TUNNEL_MACH))
        cn_fit = (
            fit["a"] * beta_wt / c["beta"] * np.sin(2 * a) * np.cos(a / 2)
            + fit["b"] * np.sin(a) ** 2
        )
        w = smootherstep(a, math.radians(BLEND_START_DEG), math.radians(BLEND_END_DEG))
        cn = (1.0 - w) * cn_fit + w * cn_est
        ca0_scale = c["ca0"] / c["ca0"][:, 1:2]  # Reynolds trend of the estimate, 1 at 10 m/s
        ward = fit["k"] * np.sin(2 * a) * np.sin(a / 2)
        out[aero.CA] = fit["ca0"] * ca0_scale * np.cos(a) ** 2 - ward
        out[aero.CN] = cn
        out[aero.CM] = -PAPER_STATIC_MARGIN_CAL * cn
        strength = (1.0 - w) * fit["b"] / c["crossflow_strength"] + w
        out[aero.CMQ] = c["cmq_points"] + strength * c["cmq_cross"]
        method = (
            "paper wind-tunnel points (Tables 6, 7, 10 m/s) fitted exactly below 10 deg, "
            f"blended to first principles by {BLEND_END_DEG:g} deg; cp "
            f"{PAPER_STATIC_MARGIN_CAL:g} cal aft of the CG; canards and damping estimated"
        )
        sources.update(
            {
                "CA": f"fit through Tables 6-7: {fit['ca0']:.6f} cos^2 a - {fit['k']:.6f} sin 2a "
                "sin(a/2); CA0 scaled with Mach by the estimated friction/Reynolds trend",
                "CN": f"fit through Tables 6-7: {fit['a']:.6f} sin 2a cos(a/2) (Prandtl-Glauert) + "
                f"{fit['b']:.6f} sin^2 a, smoothstep-blended {BLEND_START_DEG:g}-"
                f"{BLEND_END_DEG:g} deg into the first-principles CN",
                "Cm": f"-{PAPER_STATIC_MARGIN_CAL:g} CN: centre of pressure "
                f"{PAPER_STATIC_MARGIN_CAL:g} calibre aft of the CG (paper: stable; value est.)",
                "Cmq": "point forces of nose and canards + body crossflow damping scaled to the "
                "fitted crossflow",
            }
        )
    out[aero.CL_DELTA] = c["cl_delta"]
    out[aero.CLP] = c["clp"]
    out[aero.CN_DELTA] = c["cn_delta"]
    out[aero.CM_DELTA] = c["cm_delta"]
    out[aero.CA, np.isclose(alpha, 0.5 * math.pi, rtol=0.0, atol=1e-12), :] = 0.0  # not 1e-17
    return out, sources, method


def tables_of(coefficients: np.ndarray) -> aero.AeroTables:
    """Validated ``AeroTables`` of a built coefficient array."""
    return aero.validate_tables(aero.AeroTables(np.radians(ALPHA_DEG), MACH_GRID, coefficients))


def key_derivatives(af: Airframe, model: str, mach: float = WIND_TUNNEL_MACH) -> dict[str, float]:
    """Small-alpha derivatives at one Mach number (per rad; rates per ``x d / (2V)``).

    Returns:
        dict with ``CN_alpha``, ``Cm_alpha`` (about the reference station), ``static_margin_cal``
        (``-Cm_alpha / CN_alpha``, positive stable), ``CA0``, ``Cl_delta``, ``Clp``, ``Cmq``,
        ``CN_delta``, ``Cm_delta``.
    """
    h = 1e-6
    grid = np.array([0.0, WIND_TUNNEL_MACH, mach]) if mach != WIND_TUNNEL_MACH else MACH_GRID[:2]
    c, _, _ = build(af, model, np.array([0.0, h]), grid)
    j = grid.size - 1
    cn_a, cm_a = c[aero.CN, 1, j] / h, c[aero.CM, 1, j] / h
    out = {"CN_alpha": cn_a, "Cm_alpha": cm_a, "static_margin_cal": -cm_a / cn_a}
    for k in (aero.CA, aero.CL_DELTA, aero.CLP, aero.CMQ, aero.CN_DELTA, aero.CM_DELTA):
        out[aero.COEFFICIENT_NAMES[k].replace("CA", "CA0")] = c[k, 0, j]
    return out


def _number(value: float) -> str:
    """Shortest round-trip repr, always with a dot (PyYAML's YAML 1.1 reads ``1e-05`` as text)."""
    text = repr(float(value) + 0.0)
    mantissa, _, exponent = text.partition("e")
    if "." not in mantissa:
        mantissa += ".0"
    return f"{mantissa}e{exponent}" if exponent else mantissa


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def render(af: Airframe, model: str, source_file: str) -> str:
    """The table file's text (the schema of ``tvc_gym.vehicle.load_aero_table_file``)."""
    coefficients, sources, method = build(af, model)
    tables_of(coefficients)  # refuse to write tables the simulator would reject
    kd = key_derivatives(af, model)
    d = af.body_diameter_m
    lines = [
        f"# generated by python -m tvc_gym.data.aero_build from {source_file}; do not edit",
        f"# model: {model} (tvc_gym/data/aero_build.py; docs/vehicle.md, Aerodynamic tables)",
        f"# geometry and moment reference (nominal CG, x = {af.reference_station_m:g} m) read "
        f"from {source_file}",
        "# key derivatives at alpha -> 0, 10 m/s (per rad; rates per x d / 2V): "
        + ", ".join(f"{k} {v:.4g}" for k, v in kd.items()),
        "# coefficient meanings and signs: tvc_gym/physics/aero.py; values[i][j] at alpha_deg[i],"
        " mach[j]",
        f"vehicle: {af.name}",
        f"method: {_quote(method)}",
        f"reference_area_m2: {_number(math.pi * d * d / 4.0)}",
        f"reference_length_m: {_number(d)}",
        f"moment_reference_station_m: {_number(af.reference_station_m)}",
        "alpha_deg: [" + ", ".join(str(int(a)) for a in ALPHA_DEG) + "]",
        "mach: [" + ", ".join(_number(m) for m in MACH_GRID) + "]",
        "coefficients:",
    ]
    for k, name in enumerate(aero.COEFFICIENT_NAMES):
        lines += [f"  {name}:", f"    source: {_quote(sources[name])}", "    values:"]
        lines += ["      - [" + ", ".join(map(_number, row)) + "]" for row in coefficients[k]]
    return "\n".join(lines) + "\n"


def read_numbers(text: str) -> dict:
    """Parse a table file's text into plain Python data (for ``--check``)."""
    import yaml

    return yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))  # libyaml: 20x


def coefficients_agree(shipped, fresh) -> bool:
    """Whether two builds of one coefficient's ``(NA, NM)`` values agree.

    Within ``REBUILD_RTOL`` of its largest magnitude: the conditioning of the build (an exact
    comparison fails across CPUs).
    """
    shipped, fresh = np.asarray(shipped, dtype=float), np.asarray(fresh, dtype=float)
    if shipped.shape != fresh.shape:
        return False
    atol = REBUILD_RTOL * float(np.max(np.abs(fresh), initial=0.0))
    return bool(np.all(np.abs(shipped - fresh) <= atol))


def _same(shipped, fresh, path: str = "") -> bool:
    """Equal structure, text and numbers; coefficient values within ``coefficients_agree``.

    The other numbers (reference area and length, the grids) are plain IEEE arithmetic, correctly
    rounded on every machine, so they must be equal.
    """
    if path.startswith("coefficients.") and path.endswith(".values"):
        try:
            return coefficients_agree(shipped, fresh)
        except (TypeError, ValueError):  # ragged or non-numeric rows
            return False
    if isinstance(fresh, dict):
        return (
            isinstance(shipped, dict)
            and shipped.keys() == fresh.keys()
            and all(_same(shipped[k], fresh[k], f"{path}.{k}" if path else k) for k in fresh)
        )
    if isinstance(fresh, list):
        return (
            isinstance(shipped, list)
            and len(shipped) == len(fresh)
            and all(_same(a, b, path) for a, b in zip(shipped, fresh, strict=True))
        )
    return type(shipped) is type(fresh) and shipped == fresh


def main(argv: list[str] | None = None, directory: Path | None = None) -> int:
    """Regenerate (or with ``--check`` verify) every preset's table file; return the exit code."""
    parser = argparse.ArgumentParser("python -m tvc_gym.data.aero_build", description=__doc__)
    parser.add_argument("--check", action="store_true", help="exit 1 if a shipped file is stale")
    args = parser.parse_args(argv)
    folder = vehicles_dir() if directory is None else Path(directory)
    stale = []
    for name, model in PRESETS.items():
        vehicle_file = folder / f"{name}.yaml"
        af = load_airframe(vehicle_file)
        target = folder / af.table_file
        text = render(af, model, vehicle_file.name)
        if args.check:
            fresh = read_numbers(text)
            if not target.is_file() or not _same(read_numbers(target.read_text()), fresh):
                stale.append(target.name)
        else:
            target.write_text(text)
            print(f"wrote {target}")
    if stale:
        print(f"stale (run python -m tvc_gym.data.aero_build): {', '.join(stale)}", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
