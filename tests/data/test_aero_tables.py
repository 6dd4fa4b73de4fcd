"""Aerodynamic tables: the first-principles formulas against independent references, the shipped
table files against a fresh build, the paper's wind-tunnel points, signs and stability.

References (FIDELITY section 5.2, its assumed geometry: L = 1.2 m, d = 0.1 m, 0.2 m nose, four
canards root 0.06 / tip 0.03 / semi-span 0.04 m at x = 0.30 m, CG at 0.60 m):
RocketPy ``TrapezoidalFins`` (Barrowman + Diederich) and ``roll_parameters``, printed to three
decimals, so the tolerance is the rounding (6e-4); AeroSandbox ``AeroBuildup`` body-alone numbers
at 20 m/s, which use a different crossflow drag fit and put the profile drag along the wind axis,
so a few per cent is the honest agreement (the tests state each tolerance and why).
"""

import math
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from tvc_gym.data import aero_build as ab
from tvc_gym.data import aero_estimates as est
from tvc_gym.data import vehicles_dir
from tvc_gym.physics import aero

S_REF = math.pi * 0.05**2
FIDELITY_FIN = {"root": 0.06, "tip": 0.03, "span": 0.04, "sweep": math.atan(0.03 / 0.04)}
# RocketPy's default trapezoid has an unswept trailing edge (sweep length = root - tip).

FIDELITY_AIRFRAME = {
    "name": "fidelity_demo",
    "geometry": {
        "body_length_m": 1.2,
        "body_diameter_m": 0.1,
        "nose_length_m": 0.2,
        "nose_shape": "ogive",
        "canard": {
            "count": 4,
            "root_chord_m": 0.06,
            "tip_chord_m": 0.03,
            "semi_span_m": 0.04,
            "leading_edge_station_m": 0.30,
            "leading_edge_sweep_deg": math.degrees(FIDELITY_FIN["sweep"]),
            "thickness_ratio": 0.06,
        },
    },
    "mass": {"cg_station_m": [0.6, 0.0, 0.0]},
}


def fidelity_fin_slope(mach):
    f = FIDELITY_FIN
    return est.fin_normal_force_slope(f["root"], f["tip"], f["span"], f["sweep"], S_REF, mach)


# --- formulas vs RocketPy, AeroSandbox, Jorgensen (FIDELITY 5.2) ------------------------------


@pytest.mark.parametrize(("mach", "expected"), [(0.03, 1.674), (0.09, 1.676), (0.15, 1.679)])
def test_canard_set_normal_force_slope_matches_rocketpy(mach, expected):
    k_fb = est.fin_body_interference(0.05, FIDELITY_FIN["span"])
    assert k_fb == pytest.approx(1.556, abs=6e-4)
    assert 2.0 * k_fb * fidelity_fin_slope(mach) == pytest.approx(expected, abs=6e-4)


@pytest.mark.parametrize(
    ("mach", "cl_delta", "clp"),
    [(0.03, 1.377, -0.669), (0.09, 1.378, -0.670), (0.15, 1.381, -0.671)],
)
def test_roll_forcing_and_damping_match_rocketpy(mach, cl_delta, clp):
    f, r = FIDELITY_FIN, 0.05
    geo = est.fin_planform(f["root"], f["tip"], f["span"], f["sweep"])
    tau = (f["span"] + r) / r
    k_f, k_d = est.roll_forcing_interference(tau), est.roll_damping_interference(tau, 0.5)
    assert k_f == pytest.approx(0.944, abs=6e-4)  # FIDELITY: K_f = 0.944, K_d = 1.436
    assert k_d == pytest.approx(1.436, abs=6e-4)
    cna1 = fidelity_fin_slope(mach)
    lam = est.roll_geometry_integral(f["root"], f["tip"], f["span"], r)
    assert est.roll_forcing_coefficient(cna1, 4, geo["y_mac"], r, 0.1, k_f) == pytest.approx(
        cl_delta, abs=6e-4
    )
    args = (cna1, 4, geo["area"], lam, S_REF, 0.1, k_d)
    rocketpy = est.roll_damping_coefficient(*args, rocketpy_form=True)
    assert rocketpy == pytest.approx(clp, abs=6e-4)
    # The strip-consistent form uses the slope per panel area: larger by S / A_f (documented).
    assert est.roll_damping_coefficient(*args) == pytest.approx(rocketpy * S_REF / geo["area"])


def test_roll_geometry_integral_is_the_strip_integral():
    cr, ct, s, r = 0.12, 0.06, 0.12, 0.05
    y = np.linspace(r, r + s, 20001)
    chord = cr + (ct - cr) * (y - r) / s
    assert est.roll_geometry_integral(cr, ct, s, r) == pytest.approx(
        np.trapezoid(chord * y * y, y), rel=1e-8
    )


def test_jorgensen_eta_and_slender_body_centres_of_pressure():
    assert est.jorgensen_eta(12.0) == pytest.approx(0.7014, abs=5e-5)  # AeroSandbox / TR R-474
    # Potential-force station l - V/S_b: exact 2/3 (cone) and 1/3 (ellipsoid) of the nose length;
    # Barrowman's 0.466 for an ogive (his generic value; a 3-calibre tangent ogive gives ~0.46).
    for shape, fraction, tol in (
        ("cone", 2 / 3, 1e-9),
        ("ellipsoid", 1 / 3, 1e-9),
        ("ogive", 0.466, 0.02),
    ):
        body = est.body_integrals(1.2, 0.1, 0.3, shape, 0.6)
        x_cp = est.potential_center_station(1.2, body["volume"], body["base_area"])
        assert x_cp / 0.3 == pytest.approx(fraction, rel=tol)


def asb_cd_cylinder(reynolds):
    """AeroSandbox ``Cd_cylinder(subcritical_only=True)``: its crossflow drag, not Jorgensen 1.2."""
    x = np.log10(reynolds)
    return 10 ** (-0.698949236 * x + 1.046518938) + 0.704422876 + 0.084650112 * x


@pytest.mark.parametrize(
    ("alpha_deg", "cn_asb", "cm_asb", "cn_tol"),
    [
        (2, 0.0956, 0.369, 0.01),
        (5, 0.290, 0.907, 0.01),
        (10, 0.764, 1.748, 0.04),
        (20, 2.43, 3.11, None),
    ],
)
def test_jorgensen_body_matches_aerosandbox(alpha_deg, cn_asb, cm_asb, cn_tol):
    # FIDELITY's AeroSandbox body: its Cm is reproduced to 0.1 % with an ellipsoidal 0.2 m nose,
    # which identifies the shape. AeroSandbox adds its profile drag CA0 = 0.36 along the wind axis
    # (CN += CA0 sin a, no moment) and uses its own Cd_cylinder(Re_d) ~1.05-1.1 instead of 1.2.
    body = est.body_integrals(1.2, 0.1, 0.2, "ellipsoid", 0.6)
    a = math.radians(alpha_deg)
    cdc = asb_cd_cylinder(20.0 * math.sin(a) * 0.1 / est.NU0_M2_S)
    eta = est.jorgensen_eta(12.0)
    pot, cross = est.body_normal_force(a, body["base_area"], body["planform_area"], S_REF, eta, cdc)
    x_pot = est.potential_center_station(1.2, body["volume"], body["base_area"])
    cm = pot * (0.6 - x_pot) / 0.1 + cross * (0.6 - body["planform_centroid"]) / 0.1
    assert cm == pytest.approx(cm_asb, rel=0.015)
    if cn_tol is not None:
        assert pot + cross + 0.36 * math.sin(a) == pytest.approx(cn_asb, rel=cn_tol)
    else:  # known gap: 14 % below AeroSandbox's CN, same Cm (docs/vehicle.md 7.4)
        assert 0.8 < (pot + cross + 0.36 * math.sin(a)) / cn_asb < 0.9


@pytest.mark.parametrize(("speed", "ca0_asb"), [(10.0, 0.39), (20.0, 0.36), (40.0, 0.34)])
def test_zero_lift_axial_force_matches_aerosandbox(speed, ca0_asb):
    # Turbulent friction (Hoerner form factor) + 0.159 base drag vs AeroSandbox (Goetten form
    # factor 1.10): within 5 %.
    body = est.body_integrals(1.2, 0.1, 0.2, "ellipsoid", 0.6)
    cf = est.turbulent_skin_friction(speed * 1.2 / est.NU0_M2_S)
    ca0 = cf * est.body_form_factor(12.0) * body["wetted_area"] / S_REF + est.BASE_DRAG_SUBSONIC
    assert ca0 == pytest.approx(ca0_asb, rel=0.05)


def test_fidelity_pitch_derivatives_with_canards():
    # FIDELITY 5.2: Cm_alpha ~ +10.6 + 1.68 (0.60 - 0.325)/0.1 ~ +15, Cmq ~ -125 (point forces);
    # both rounded estimates, 5 %.
    af = ab.Airframe.from_mapping(FIDELITY_AIRFRAME)
    kd = ab.key_derivatives(af, "estimated", mach=0.03)
    assert kd["Cm_alpha"] == pytest.approx(15.0, rel=0.05)
    assert kd["Cmq"] == pytest.approx(-125.0, rel=0.05)
    assert kd["CN_delta"] == pytest.approx(1.674, abs=1e-3)  # 2 panels: the set's CN_alpha


@pytest.mark.parametrize("slope", [3.66, 4.0155])  # FIDELITY's and the paper's canards
def test_canard_panel_curve_is_linear_then_saturates(slope):
    sat = math.radians(17.5)
    alpha = np.radians(np.linspace(0.0, 90.0, 901))
    c_n, weight = est.canard_panel_normal_force(alpha, slope, sat)
    assert est.canard_panel_normal_force(1e-6, slope, sat)[0] / 1e-6 == pytest.approx(
        slope, rel=1e-6
    )
    assert np.all(np.diff(c_n[alpha < sat]) > 0.0)
    cap = max(slope * math.sin(sat), est.FLAT_PLATE_DRAG_90)
    assert np.all(c_n <= 1.06 * cap) and np.all(c_n >= 0.95 * np.maximum.accumulate(c_n))
    assert c_n[-1] == pytest.approx(est.FLAT_PLATE_DRAG_90, rel=1e-6)
    assert weight[0] == 0.0 and weight[-1] == pytest.approx(1.0)
    deflection, rate = est.canard_effectiveness(alpha, slope, sat)
    assert deflection[0] == pytest.approx(1.0, abs=1e-6) and rate[0] == pytest.approx(1.0, abs=1e-6)
    assert deflection[-1] == pytest.approx(0.0, abs=1e-6)
    assert rate[-1] == pytest.approx(c_n[-1] / slope, rel=1e-6)  # flat-plate drag damping


# --- the shipped table files ------------------------------------------------------------------


@pytest.fixture(scope="module", params=sorted(ab.PRESETS))
def preset(request):
    name = request.param
    af = ab.load_airframe(vehicles_dir() / f"{name}.yaml")
    coefficients, _, _ = ab.build(af, ab.PRESETS[name])
    return name, af, ab.tables_of(coefficients)


def test_shipped_files_equal_a_fresh_build(tmp_path):
    assert ab.main(["--check"]) == 0
    for name in ab.PRESETS:
        shutil.copy(vehicles_dir() / f"{name}.yaml", tmp_path)
    assert ab.main(["--check"], directory=tmp_path) == 1  # no tables there: stale
    assert ab.main([], directory=tmp_path) == 0
    assert ab.main(["--check"], directory=tmp_path) == 0
    stale = tmp_path / "tvc_av_aero.yaml"
    stale.write_text(stale.read_text().replace("0.16509196523834208", "0.1651", 1))
    assert ab.main(["--check"], directory=tmp_path) == 1


def test_shipped_files_load_and_validate(preset):
    name, af, fresh = preset
    vehicle = pytest.importorskip("tvc_gym.vehicle")
    tables, reference, sources = vehicle.load_aero_table_file(vehicles_dir() / af.table_file)
    aero.validate_tables(tables)
    # Not bit for bit: numpy's elementary functions and LAPACK differ by CPU (ab.REBUILD_RTOL).
    for k in range(aero.NUM_COEFFICIENTS):
        assert ab.coefficients_agree(tables.coefficients[k], fresh.coefficients[k]), k
    assert reference["moment_reference_station_m"] == af.reference_station_m == 0.6
    assert reference["reference_area_m2"] == pytest.approx(S_REF, rel=1e-15)
    assert reference["vehicle"] == name
    assert all(sources[f"coefficients.{n}"] for n in aero.COEFFICIENT_NAMES)
    assert 5.0 in np.degrees(tables.alpha_rad).round(12) and 10.0 in ab.ALPHA_DEG


class _OtherMachineNumpy:
    """numpy whose ``sin``, ``cos`` and ``log`` are off by a value-dependent -8..+7 ulp: another
    CPU's kernels (numpy's AVX-512 paths against the scalar libm differ in the last bits)."""

    def __getattr__(self, name):
        return getattr(np, name)

    def _jitter(fn):  # a plain function while the class body runs
        def perturbed(x, *args, **kwargs):
            y = np.asarray(fn(x, *args, **kwargs), dtype=float)
            bits = np.asarray(x, dtype=float).view(np.uint64) * np.uint64(0x9E3779B97F4A7C15)
            ulp = (bits >> np.uint64(60)).astype(float) - 8.0
            return y * (1.0 + ulp * np.finfo(float).eps)

        return perturbed

    sin = staticmethod(_jitter(np.sin))
    cos = staticmethod(_jitter(np.cos))
    log = staticmethod(_jitter(np.log))


def test_check_accepts_another_machines_last_bits(monkeypatch):
    # Regression: a fresh build on an AMD EPYC differed from the shipped files by 5.5e-10 relative
    # (the canard central difference of step 1e-6 magnifies last-bit differences 1e6 times) and
    # --check, at 1e-10, called them stale; the bound is now derived from that conditioning.
    other = _OtherMachineNumpy()
    monkeypatch.setattr(est, "np", other)
    monkeypatch.setattr(ab, "np", other)
    assert ab.main(["--check"]) == 0
    for name, model in ab.PRESETS.items():
        af = ab.load_airframe(vehicles_dir() / f"{name}.yaml")
        fresh = ab.build(af, model)[0]
        monkeypatch.setattr(est, "np", np)
        monkeypatch.setattr(ab, "np", np)
        exact = ab.build(af, model)[0]
        monkeypatch.setattr(est, "np", other)
        monkeypatch.setattr(ab, "np", other)
        assert np.any(fresh != exact)  # the perturbation reaches the tables
        for k in range(aero.NUM_COEFFICIENTS):
            assert ab.coefficients_agree(fresh[k], exact[k])
            # ...and the bound still sees a change of 1e-7 of the scale (an edit, a new formula).
            edited = exact[k].copy()
            edited[7, 1] += 1e-7 * np.max(np.abs(exact[k]))
            assert not ab.coefficients_agree(edited, exact[k])


def test_check_passes_on_numpys_scalar_paths():
    # numpy's SIMD dispatch off (the kernels of a CPU without AVX-512): the shipped files, built
    # with them on, are not stale. Where the CPU has no AVX-512 both runs take the same path.
    features = "AVX512F AVX512CD AVX512VL AVX512BW AVX512DQ AVX512_SKX AVX512_CLX AVX512_CNL"
    env = dict(os.environ, NPY_DISABLE_CPU_FEATURES=features + " AVX512_ICL X86_V4")
    code = "import sys; from tvc_gym.data import aero_build; sys.exit(aero_build.main(['--check']))"
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize(("alpha_deg", "cl", "cd"), ab.PAPER_POINTS)
def test_tvc_av_reproduces_the_wind_tunnel_points(alpha_deg, cl, cd):
    # Paper Tables 6 and 7 (wind-tunnel column), 10 m/s at sea level; required within 1 %.
    tables = ab.tables_of(ab.build(ab.load_airframe(vehicles_dir() / "tvc_av.yaml"), "paper")[0])
    got_cl, got_cd = aero.lift_drag_coefficients(tables, math.radians(alpha_deg), 10.0 / 340.294)
    assert got_cl == pytest.approx(cl, rel=0.01)
    assert got_cd == pytest.approx(cd, rel=0.01)
    assert got_cl == pytest.approx(cl, rel=1e-6) and got_cd == pytest.approx(cd, rel=1e-6)  # exact


def test_signs_and_limits(preset):
    _, _, t = preset
    c = t.coefficients
    assert np.all(c[aero.CN, 0] == 0.0) and np.all(c[aero.CA, -1] == 0.0)
    assert np.all(c[aero.CN, 1:] > 0.0)
    assert np.all(c[aero.CLP, :-1] < 0.0) and np.all(c[aero.CLP] < 0.0)
    assert np.all(c[aero.CMQ] < 0.0)
    assert np.all(c[aero.CL_DELTA, :-1] > 0.0)  # 0 at 90 deg: deflecting a broadside canard
    assert np.all(c[aero.CN_DELTA, :-1] > 0.0) and np.all(c[aero.CM_DELTA, :-1] > 0.0)
    assert np.all(np.abs(np.diff(c[aero.CN], axis=0)) < 0.5)  # smooth: < 0.5 per degree


def test_static_stability_about_the_cg(preset):
    name, af, t = preset
    cm_alpha = (t.coefficients[aero.CM, 1] - t.coefficients[aero.CM, 0]) / math.radians(1.0)
    kd = ab.key_derivatives(af, ab.PRESETS[name])
    if name == "tvc_av":  # paper: stable, Cm decreasing with alpha (Fig. 15)
        assert np.all(cm_alpha < 0.0)
        assert np.all(np.diff(t.coefficients[aero.CM, :21], axis=0) < 0.0)
        assert kd["static_margin_cal"] == pytest.approx(ab.PAPER_STATIC_MARGIN_CAL)
    else:  # finless body, big canards ahead of the CG: unstable (FIDELITY: +10..+15 without them)
        assert np.all(cm_alpha > 0.0)
        assert kd["Cm_alpha"] > 10.0 and kd["static_margin_cal"] < 0.0


def test_paper_fit_is_exact_and_physical():
    fit = ab.paper_fit()
    for alpha_deg, cl, cd in ab.PAPER_POINTS:
        a = math.radians(alpha_deg)
        cn = fit["a"] * math.sin(2 * a) * math.cos(a / 2) + fit["b"] * math.sin(a) ** 2
        ca = fit["ca0"] * math.cos(a) ** 2 - fit["k"] * math.sin(2 * a) * math.sin(a / 2)
        assert cn * math.cos(a) - ca * math.sin(a) == pytest.approx(cl, rel=1e-12)
        assert cn * math.sin(a) + ca * math.cos(a) == pytest.approx(cd, rel=1e-12)
    # The Ward axial share of the potential force has theory coefficient S_b/S = 1: the fit's 0.84
    # supports the form; CA0 = 0.165 extrapolates CD to 0 deg.
    assert 0.7 < fit["k"] < 1.0 and 0.15 < fit["ca0"] < 0.18


def test_nan_lookup_propagates_nan():
    """A NaN incidence (a diverged state) gives NaN coefficients, compiled or not, never a raise."""
    from tvc_gym.physics.aero import grid_interval

    grid = np.linspace(0.0, 1.0, 5)
    index, weight = grid_interval(grid, float("nan"))
    assert index == 0 and math.isnan(weight)
    assert grid_interval.py_func(grid, float("nan"))[0] == 0


def test_grid_interval_locates_like_searchsorted():
    """The O(1) guess plus walk finds the same cell as ``np.searchsorted`` on uniform, graded and
    random grids (nodes, both ends and beyond included), with the exact linear weight."""
    from tvc_gym.physics.aero import grid_interval

    rng = np.random.default_rng(0)
    grids = [
        np.radians(np.arange(0.0, 91.0)),  # the tables' 1-degree alpha grid
        np.array([0.0, 0.0293863, 0.05, 0.1, 0.15, 0.2, 0.3]),  # their Mach grid
        np.geomspace(1e-3, 10.0, 17),
        np.cumsum(rng.uniform(1e-3, 1.0, 40)),
    ]
    for grid in grids:
        xs = np.concatenate(
            [grid, rng.uniform(grid[0] - 1.0, grid[-1] + 1.0, 400), [-np.inf, np.inf]]
        )
        for x in xs:
            i, w = grid_interval(grid, float(x))
            if x <= grid[0]:
                assert (i, w) == (0, 0.0)
            elif x >= grid[-1]:
                assert (i, w) == (grid.size - 2, 1.0)
            else:
                assert i == np.searchsorted(grid, x, side="right") - 1
                assert w == (x - grid[i]) / (grid[i + 1] - grid[i])
