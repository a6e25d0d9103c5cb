"""fin swim in 2D against independent values: Theodorsen's lift and moment, Garrick's thrust and
efficiency, Wagner's indicial lift and the steady slope 2 pi (flow.reference); a plate's added
mass in a slow stream; convergence in steps and panels; the elastic energy's balance; the
flexible fin's resonance; and the command, the file and bad input."""

from pathlib import Path

import h5py
import numpy as np
import pytest

from fincli import swim
from fincli.config import ConfigError, parse_case, pivot_warning, with_values
from fincli.flow import reference as ref
from fincli.flow.sheet import Sheet
from fincli.flow.stream2d import Pose, Stream, Structure
from fincli.flow.stream3d import Held
from fincli.geometry import build_mesh
from fincli.strip.system import assemble

from conftest import fin

ROOT = Path(__file__).resolve().parents[1]
C, U, RHO = 0.8, 2.0, 1000.0

# One glass/epoxy ply made a million times stiffer: a rigid plate (tip deflection < 1e-4 of the
# heave), the structure and the stream coupled as in every run.
STIFF = """
name: stiff
fin:
  layers:
    - {length: 0.8, angle: 0}
materials:
  ply:
    orthotropic: {E1: 2.4e16, E2: 7.6e15, E3: 7.6e15, G12: 2.9e15, G13: 2.9e15, G23: 3.0e15,
                  nu12: 0.25, nu13: 0.25, nu23: 0.25, density: 1650}
mesh: {fin_size: 2.9e-3, far_size: 0.4}
swim: {speed: 2.0, cycles: 8, friction: none}
"""


@pytest.fixture(scope="module")
def stiff():
    case = parse_case(STIFF, "<stiff>")
    return assemble(case, build_mesh(case), water=False)


_KICKS = {}


def kick(sys_, k, heave=0.0, pitch=0.0, phase=0.0, **swim_keys):
    """A small kick at reduced frequency k: heave [m] and pitch [deg] about the root, the
    pitch leading by `phase` [deg]; returns (out, attrs, case), each kick run once a session.
    A cycle carries the wake pi / k chords: at k = 0.1 four cycles (126 chords) instead of
    eight, which change the lift, moment, thrust and efficiency by less than 1e-3 of themselves,
    and 256 steps a cycle (8 a chord of travel) instead of the auto 503: against Theodorsen and
    Garrick the lift and moment within 5e-4 in amplitude and 2e-3 rad, the thrust and efficiency
    within 3.2e-3 (at 503 steps: 2e-4, 6e-4 rad, 1.6e-3), in a third of the time."""
    if k < 0.5:
        swim_keys = {"cycles": 4, "steps_per_cycle": 256, **swim_keys}
    key = (id(sys_), k, heave, pitch, phase, tuple(sorted(swim_keys.items())))
    if key not in _KICKS:
        f = k * U / (np.pi * C)
        case = with_values(sys_.case, {"dynamic.kinematics.frequency": f, "dynamic.kinematics.heave_amplitude": heave,
                                       "dynamic.kinematics.pitch_amplitude": pitch, "dynamic.kinematics.phase": phase,
                                       **{f"swim.{k_}": v for k_, v in swim_keys.items()}})
        out, attrs, _ = swim.run(sys_, case=case)
        _KICKS[key] = out, attrs, case
    return _KICKS[key]


def phasor(out, key, f):
    h = out["histories"]
    sel = out["last_cycle"]
    t = h["time"][sel]
    return 2 * np.mean(h[key][sel] * np.exp(-2j * np.pi * f * t))


def theodorsen(case, heave, pitch, phase):
    """reference.harmonic for the swim's kinematics: h = heave sin(w t - phase) up, the fin's
    counter-clockwise pitch theta = pitch sin(w t) is Theodorsen's alpha = -theta (nose down),
    about the leading edge (a = -1); his moment is nose up, the swim's counter-clockwise."""
    k = case.dynamic.kinematics
    w = 2 * np.pi * k.frequency
    return ref.harmonic(w, U, C, RHO, h=-1j * heave * np.exp(-1j * np.radians(phase)),
                        alpha=1j * np.radians(pitch), a=-1.0)


@pytest.mark.parametrize("k", [0.1, 0.5, 1.0, 2.0])
@pytest.mark.parametrize("motion", ["heave", "pitch"])
def test_rigid_fin_against_theodorsen(stiff, motion, k):
    """Lift and moment of the rigid fin in small pure heave (0.01 c) and pure pitch (0.5 deg about
    the leading edge): amplitude and phase within 1 % of Theodorsen's (measured: 0.23 % and 0.0053 rad at most)."""
    heave, pitch = (0.01 * C, 0.0) if motion == "heave" else (0.0, 0.5)
    out, attrs, case = kick(stiff, k, heave, pitch)
    assert attrs["tip_peak"] < 1e-4 * max(heave, np.radians(pitch) * C)
    th = theodorsen(case, heave, pitch, 0.0)
    f = case.dynamic.kinematics.frequency
    for got, want in ((phasor(out, "lift", f), th["lift"]), (-phasor(out, "moment", f), th["moment"])):
        r = got / want
        assert abs(abs(r) - 1) < 0.01 and abs(np.angle(r)) < 0.01, (motion, k, abs(r), np.angle(r))


@pytest.mark.parametrize("k", [0.1, 0.5, 1.0, 2.0])
@pytest.mark.parametrize("motion", ["heave", "heave+pitch"])
def test_rigid_fin_against_garrick(stiff, motion, k):
    """Mean thrust (the leading-edge suction included) and efficiency within 2 % of Garrick's, for
    pure heave and for heave with a pitch of 0.5 deg leading it by 90 deg (measured: 0.32 %)."""
    heave, pitch, phase = (0.01 * C, 0.0, 0.0) if motion == "heave" else (0.01 * C, 0.5, 90.0)
    out, attrs, case = kick(stiff, k, heave, pitch, phase)
    th = theodorsen(case, heave, pitch, phase)
    assert attrs["mean_thrust"] == pytest.approx(th["thrust"], rel=0.02)
    assert attrs["efficiency"] == pytest.approx(th["efficiency"], rel=0.02)


def test_suction_off_leaves_the_pressure_thrust(stiff):
    """Pure heave has no pressure thrust to first order (the jump pushes across the stream): with
    leading_edge_suction off the mean thrust is some 1e-3 of Garrick's, all of which is suction."""
    on = kick(stiff, 0.5, 0.01 * C)[1]
    off = kick(stiff, 0.5, 0.01 * C, leading_edge_suction=False)[1]
    assert abs(off["mean_thrust"]) < 0.02 * on["mean_thrust"]
    assert on["mean_suction"] == pytest.approx(on["mean_thrust"] - off["mean_thrust"], rel=0.02)


def _rigid_stream(motion, dt, c=C, n_terms=16):
    sh = Sheet.of(c, n_terms)
    none, e, eq = np.zeros((0, 0)), np.zeros((len(sh.theta_m), 0)), np.zeros((len(sh.theta_q), 0))
    st = Structure(none, None, none, np.zeros((0, 4)), e, e, eq, eq, np.zeros((2, 0)))
    return Stream(st, sh, Pose(motion, np.zeros(2)), np.zeros(2), U, RHO, dt)


def test_free_wake_equals_the_prescribed_one_at_small_amplitude(stiff):
    """A free wake (convected by the stream and the velocity the sheet and the wake induce) runs,
    and at a small heave (0.01 c, k = 1, three cycles) its lift amplitude and mean thrust are the
    prescribed wake's within 1e-4 (measured: 5e-5 and 3e-5): the induced velocities are of the
    order of the heave's, and they move the wake by a small fraction of its own spacing."""
    pre, a_pre, case = kick(stiff, 1.0, 0.01 * C, cycles=3)
    free, a_free, _ = kick(stiff, 1.0, 0.01 * C, cycles=3, wake="free")
    assert a_free["wake"] == "free" and a_pre["wake"] == "prescribed"
    f = case.dynamic.kinematics.frequency
    assert abs(phasor(free, "lift", f) / phasor(pre, "lift", f) - 1) < 1e-4
    assert a_free["mean_thrust"] == pytest.approx(a_pre["mean_thrust"], rel=1e-4)
    assert not np.allclose(free["frames"][-1]["wake"], pre["frames"][-1]["wake"], rtol=0, atol=1e-9)


@pytest.mark.parametrize("T, P, regime", [(2.0, 4.0, "propulsion"), (-1.0, 4.0, "drag"), (-1.0, -4.0, "harvesting"),
                                           (1.0, -4.0, "harvesting"), (0.0, 4.0, "drag")])
def test_an_efficiency_only_for_thrust_from_the_ankles_power(T, P, regime):
    """Froude's T U / P is the propulsive efficiency only where the fin makes thrust for power the
    ankle gives; a drag (T <= 0) or power from the water (P <= 0) has none (NaN), and the regime
    is named."""
    eta = swim.propulsive_efficiency(T, P, 1.5)
    assert swim.regime(T, P) == regime
    assert (eta == pytest.approx(T * 1.5 / P)) if regime == "propulsion" else np.isnan(eta)


def test_the_cycle_error_follows_the_start_ups_decay():
    """Cycle means that settle as m_n = m + A n^-q (the start-up from rest dies off so, about as
    n^-1.6 on A-5L): the estimate from the last three within 2 % of the true |m_n - m| / |m_n|,
    where the change between the last two cycles is a third of it; a series that does not settle
    monotonically falls back on that change."""
    for q in (1.0, 1.6, 3.0):
        means = [(5.0 * (1 + 0.02 * n ** -q), 9.0 * (1 - 0.01 * n ** -q)) for n in range(1, 7)]
        true = max(abs(means[-1][0] / 5.0 - 1), abs(means[-1][1] / 9.0 - 1))
        assert swim.cycle_error(means) == pytest.approx(true, rel=0.02)
    means = [(5.0 * (1 + 0.02 * n ** -1.6), 9.0) for n in range(1, 7)]
    assert swim._change(means[-2], means[-1]) < 0.4 * swim.cycle_error(means)
    wobble = [(1.0, 1.0), (1.1, 1.0), (1.05, 1.0)]
    assert swim.cycle_error(wobble) == pytest.approx(swim._change(wobble[-2], wobble[-1]))


def test_sudden_start_against_wagner_and_the_steady_slope():
    """A plate started at 1 deg: its lift over the first ten chords of travel within 2 % of
    Wagner's (measured: 0.1 % from 0.5 semichords on), and lift / phi(s) at 40 semichords within
    0.5 % of the steady 2 pi alpha (the slope 2 pi)."""
    alpha = np.radians(1.0)
    dt = 0.01 * C / U
    s = _rigid_stream(Held(-alpha), dt)
    out = [s.step() for _ in range(int(round(20 * C / (U * dt))))]
    t = np.array([o["time"] for o in out])
    sv = U * t / (C / 2)
    L = np.array([o["lift"] for o in out]) / (np.pi * RHO * C * U ** 2 * alpha)
    for target in (1.0, 2.0, 5.0, 10.0, 20.0):
        i = int(np.argmin(np.abs(sv - target)))
        assert L[i] == pytest.approx(ref.wagner(sv[i])[0], rel=0.02), target
    i = int(np.argmin(np.abs(sv - 40)))
    assert L[i] / ref.wagner(sv[i])[0] == pytest.approx(1.0, rel=0.005)


def test_slow_stream_added_mass(stiff):
    """Heave at k = 50 (U = 2 m/s, 40 Hz; the stream hardly moves in a cycle): the lift's part in
    phase with the acceleration is the plate's added mass rho pi c^2 / 4 within 1 %."""
    out, attrs, case = kick(stiff, 50.0, 1e-4 * C, cycles=4)
    f = case.dynamic.kinematics.frequency
    w = 2 * np.pi * f
    acc = -w ** 2 * (-1j * 1e-4 * C)                      # the heave's acceleration phasor
    L = phasor(out, "lift", f)
    m = -(L * np.conj(acc)).real / abs(acc) ** 2
    assert m == pytest.approx(ref.added_mass_heave(C, RHO), rel=0.01)


def test_convergence_in_steps_and_panels():
    """The seed fin A-3L (flexible), kicked with the paper's amplitudes and frequency feathered
    along its path (phase -90 deg) at 1 m/s, four cycles, 32 to 512 steps a cycle: the mean
    thrust and power converge at least at first order in the step (each doubling's change at
    most 0.55 of the one before; with the newest wake element lagged in V_t and a near wake of
    one panel, the order was 0.2 to 0.5); `step_error`'s Richardson estimate from 64, 128 and
    256 steps is within a factor 2 of the 128-step run's distance to the converged values
    (extrapolated from 256 and 512); the default is within 1 % of them in thrust and
    efficiency; the panels change them by less than 1e-3 from 8 to 32 terms."""
    from fincli.config import load_case

    case = load_case(ROOT / "configs" / "A-3L.yaml", {"dynamic": {"kinematics": {"phase": -90}},
                                                      "swim": {"speed": 1.0, "cycles": 4},
                                                      "mesh": {"fin_size": 1.45e-3, "far_size": 0.4}})
    s = assemble(case, build_mesh(case), water=False)

    def go(**kw):
        return swim.run(s, case=with_values(case, {f"swim.{k}": v for k, v in kw.items()}))[1]

    runs = {n: go(steps_per_cycle=n) for n in (32, 64, 128, 256, 512)}
    for key in ("mean_thrust", "mean_power"):
        v = [runs[n][key] for n in sorted(runs)]
        d = np.diff(v)
        assert np.all(np.abs(d[1:]) <= 0.55 * np.abs(d[:-1])), (key, d)
    converged = {}
    for key in ("mean_thrust", "mean_power"):
        d1, d2 = runs[256][key] - runs[128][key], runs[512][key] - runs[256][key]
        converged[key] = runs[512][key] + d2 / (d1 / d2 - 1)
    est = swim.step_error(runs[64], runs[128], runs[256], 1.0)
    assert est["steps_order_observed"]
    for key in ("thrust", "power"):
        true = converged[f"mean_{key}"] / runs[128][f"mean_{key}"] - 1
        assert 0.5 < est[f"steps_error_{key}"] / true < 2.0, (key, est[f"steps_error_{key}"], true)
    best = np.array([converged["mean_thrust"], converged["mean_thrust"] / converged["mean_power"]])
    n_default = swim.steps_per_cycle(case, 1.0)
    default = runs[n_default] if n_default in runs else go()       # (the default is 128 steps here: run above)
    assert np.all(np.abs(np.array([default["mean_thrust"], default["efficiency"]]) / best - 1) < 0.01)
    p8, p32 = go(panels=8), go(panels=32)
    assert np.all(np.abs(np.array([p8["mean_thrust"], p8["efficiency"]]) / [p32["mean_thrust"], p32["efficiency"]]
                         - 1) < 1e-3)


def test_the_elastic_energy_of_a_cycle_balances():
    """Over the periodic last cycle the work of the frame's loads and of the water on the fin's
    elastic motion cancel (its energy comes back), to the scheme's error: below 1e-4 of the
    cycle's mean power at the default steps, and smaller at twice the steps."""
    from fincli.config import load_case

    case = load_case(ROOT / "configs" / "A-3L.yaml", {"dynamic": {"kinematics": {"phase": -90}},
                                                      "swim": {"speed": 1.0},
                                                      "mesh": {"fin_size": 1.45e-3, "far_size": 0.4}})
    s = assemble(case, build_mesh(case), water=False)
    a = swim.run(s)[1]
    fine = swim.run(s, steps=2 * a["steps_per_cycle"], cycles=a["cycles"])[1]
    assert a["energy_residual"] < 1e-4 and fine["energy_residual"] < a["energy_residual"]
    assert abs(a["elastic_power_water"]) > 0                # the fin does bend


BAD = [
    ("swim: {speed: 0}\n", "swim.speed", "> 0"),
    ("swim: {speed: -1.5}\n", "swim.speed", "> 0"),
    ("swim: {speed: .nan}\n", "swim.speed", "finite"),
    ("swim: {speed: null}\n", "swim.speed", "required"),
    ("swim: {speed: fast}\n", "swim.speed", "expected a speed [m/s] or self-propelled"),
    ("swim: {cycles: 0}\n", "swim.cycles", "from 1"),
    ("swim: {cycles: many}\n", "swim.cycles", "auto or a whole number"),
    ("swim: {steps_per_cycle: 4}\n", "swim.steps_per_cycle", "from 8"),
    ("swim: {wake: sticky}\n", "swim.wake", "prescribed"),
    ("swim: {leading_edge_suction: maybe}\n", "swim.leading_edge_suction", "true or false"),
    ("swim: {friction: blasius}\n", "swim.friction", "ittc-1957"),
    ("swim: {panels: 1}\n", "swim.panels", "from 2"),
    ("swim: {panels: 201}\n", "swim.panels", "to 200"),
    ("swim: {panels: 2.5}\n", "swim.panels", "auto or a whole number"),
    ("swim: {panels: fine}\n", "swim.panels", "auto or a whole number"),
    ("swim: {wake: 1}\n", "swim.wake", "prescribed"),
    ("swim: {wake: null}\n", "swim.wake", "prescribed"),
    ("swim: {friction: null}\n", "swim.friction", "ittc-1957"),
    ("swim: {leading_edge_suction: 1}\n", "swim.leading_edge_suction", "true or false"),
    ("swim: {wake_length: 0}\n", "swim.wake_length", "> 0"),
    ("swim: {basis: 0}\n", "swim.basis", ">= 1"),
    ("swim: {structure: full}\n", "swim.structure", "condensed"),
    ("swim: {structure: null}\n", "swim.structure", "reduced"),
    ("swim: {structure: condensed}\n", "swim.structure", "the 3D plate's"),
    ("swim: {sped: 2}\n", "swim.sped", "did you mean 'speed'"),
    ("water: {viscosity: 0}\n", "water.viscosity", "> 0"),
]


@pytest.mark.parametrize("text, key, words", BAD)
def test_bad_swim_config(text, key, words):
    with pytest.raises(ConfigError) as e:
        parse_case("fin:\n  layers:\n    - {length: 0.8}\n" + text, "<bad>")
    assert e.value.key == key and words in str(e.value), str(e.value)


def test_bad_swim_options_are_one_line(tmp_path):
    cfg = ROOT / "configs" / "A-2L.yaml"
    for args, key in ((["--speed", "0"], "swim.speed"), (["--cycles", "0"], "swim.cycles"),
                      (["--wake", "loose"], "swim.wake"), (["--structure", "full"], "swim.structure")):
        r = fin("swim", cfg, "-o", tmp_path / "x.h5", *args)
        assert r.returncode == 2 and key in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert not (tmp_path / "x.h5").exists()


def test_richardson_recovers_a_known_order_and_limit():
    """`swim.richardson` on means that converge as m + C h^p (h halving from coarse to fine):
    the order p and the base's error (m - base) / base exactly, for p = 1 and 2.5; changes that
    do not shrink show no order and are flagged."""
    from fincli import swim

    for p in (1.0, 2.5):
        runs = [{"mean_thrust": 10.0 + 3.0 * h ** p, "mean_power": 40.0 - 5.0 * h ** p} for h in (0.4, 0.2, 0.1)]
        for r in runs:
            r["efficiency"] = swim.propulsive_efficiency(r["mean_thrust"], r["mean_power"], 1.0)
        out = swim.richardson(*runs, speed=1.0, what="panels")
        assert out["panels_order_thrust"] == pytest.approx(p, rel=1e-9)
        assert out["panels_order_power"] == pytest.approx(p, rel=1e-9)
        assert out["panels_error_thrust"] == pytest.approx(10.0 / runs[1]["mean_thrust"] - 1, rel=1e-9)
        assert out["panels_error_efficiency"] == pytest.approx(0.25 / runs[1]["efficiency"] - 1, rel=1e-9)
        assert out["panels_order_observed"]
    flat = [{"mean_thrust": t, "mean_power": 40.0, "efficiency": t / 40.0} for t in (10.0, 10.1, 10.2)]
    assert not swim.richardson(*flat, speed=1.0, what="steps")["steps_order_observed"]


def test_swim_command_writes_the_swim_beside_the_modes(tmp_path):
    """`fin swim --check-steps --check-panels` into a file that holds `fin modal`'s results: /swim with units on
    every dataset and the wake, the step and the panel errors by Richardson over half and twice
    the steps and the sheet's terms, /modal kept; fin show and fin export know it."""
    cfg = ROOT / "configs" / "A-2L.yaml"
    out = tmp_path / "r.h5"
    coarse = ["--fin-size", 1.45e-3, "--far-size", 0.4, "--mesh-dir", tmp_path / "meshes"]
    assert fin("modal", cfg, "-o", out, *coarse).returncode == 0
    r = fin("swim", cfg, "-o", out, *coarse, "--speed", 1.5, "--cycles", 3, "--steps-per-cycle", 48,
            "--check-steps", "--check-panels")
    assert r.returncode == 0, r.stderr
    assert "step error (Richardson, 24/48/96 steps): thrust" in r.stdout
    assert "panel error (Richardson, 8/16/32 panels): thrust" in r.stdout
    for words in ("mean thrust", "friction", "net thrust", "mean power", "efficiency", "Strouhal", "C_T, C_P",
                  "tip deflection"):
        assert words in r.stdout
    with h5py.File(out) as f:
        assert "modal" in f and "swim" in f
        g = f["swim"]
        for name in ("time", "heave", "pitch", "thrust", "suction", "friction", "lift", "moment", "power",
                     "tip_displacement", "wake/positions", "wake/strengths", "wake/fin"):
            assert "units" in g[name].attrs, name
        assert g["thrust"].attrs["units"] == "N/m" and g["power"].attrs["units"] == "W/m"
        assert g.attrs["speed"] == 1.5 and g.attrs["cycles"] == 3 and g.attrs["steps_per_cycle"] == 48
        assert len(g["time"]) == 3 * 48
        off = g["wake/offsets"][()]
        assert off[-1] == len(g["wake/strengths"]) and np.all(np.diff(off) > 0)
        a = g.attrs
        # At 1.5 m/s this kick makes drag and the water drives the ankle (T < 0, P < 0): T U / P of
        # the two negatives (1.17) is no efficiency, and none is given.
        assert a["mean_thrust"] < 0 and a["mean_power"] < 0 and a["regime"] == "harvesting"
        assert np.isnan(a["efficiency"]) and np.isnan(a["net_efficiency"])
        assert np.isfinite(a["steps_error_thrust"]) and np.isfinite(a["steps_check_power"])
        assert np.isnan(a["steps_error_efficiency"])            # no efficiency to be in error
        assert list(a["panels_checked"]) == [8, 16, 32] and np.isfinite(a["panels_error_thrust"])
    assert "warning: the water drives the ankle: mean power -" in r.stderr
    assert "no propulsive efficiency (NaN)" in r.stderr
    assert "swim at 1.5 m/s" in fin("show", out).stdout
    r = fin("export", out, "-o", tmp_path / "vtk")
    assert r.returncode == 0 and "swim" in r.stdout, r.stderr


@pytest.fixture(scope="module")
def seed_a3():
    from fincli.config import load_case

    case = load_case(ROOT / "configs" / "A-3L.yaml", {"mesh": {"fin_size": 1.45e-3, "far_size": 0.4}})
    return case, assemble(case, build_mesh(case), water=False)


def test_wet_frequency_in_a_slow_stream_against_a_large_pool(seed_a3, tmp_path):
    """The flexible A-3L released in a 0.05 m/s stream rings at its first wet frequency; fin modal's
    incompressible water in a 40 x 20 m pool (walls 20 chords away; elements graded at 0.12 m per
    m) gives it for the 2D fin of 5.8 mm: within 2 % (measured: the sheet 0.8 % higher, as a
    plate without thickness carries less water)."""
    from fincli import modal
    from fincli.runs import prepare

    case, s = seed_a3
    f_stream, zeta = swim.release(s, 0.05, guess=0.8)
    big = with_values(case, {"pool.length": 40.0, "pool.depth": 20.0, "mesh.far_size": 0.3, "mesh.grading": 2.0})
    pool = modal.solve(prepare(big, tmp_path).system, "water-incompressible", 1).frequency[0]
    assert f_stream == pytest.approx(pool, rel=0.02), (f_stream, pool)
    assert f_stream > pool and 0 < zeta < 0.1


def test_the_resonance_shows_in_the_thrust(seed_a3):
    """A small heave (1 cm) of A-3L at 0.25 m/s, kick frequency swept through its first wet
    frequency: thrust per heave squared peaks inside the sweep, within 15 % of the fin's wet
    frequency in that stream (`swim.release`), where it is ten times its value at the sweep's
    start. Six cycles of 64 steps (the thrusts within 2 % of the auto steps' and cycles', which
    take six times as long)."""
    case, s = seed_a3
    f_wet, _ = swim.release(s, 0.25, guess=0.8)
    base = with_values(case, {"dynamic.kinematics.heave_amplitude": 0.01, "dynamic.kinematics.pitch_amplitude": 0.0,
                              "dynamic.kinematics.phase": 0.0, "swim.speed": 0.25, "swim.cycles": 6,
                              "swim.steps_per_cycle": 64})
    fs = np.array([0.5, 0.65, 0.8, 0.95, 1.1]) * f_wet / 0.8
    T = np.array([swim.run(s, case=with_values(base, {"dynamic.kinematics.frequency": float(f)}))[1]["mean_thrust"]
                  for f in fs])
    i = int(np.argmax(T))
    assert 0 < i < len(fs) - 1, T
    assert fs[i] == pytest.approx(f_wet, rel=0.15) and T[i] > 10 * T[0], (fs, T, f_wet)


def test_the_ankle_given_relative_to_the_fin():
    """fin.pivot as {along: f} (a fraction of the length behind the root, on the mid-line) or
    {from_root: [dx, dy]} needs no pool coordinates; a point given in the pool's coordinates that
    lies far from the fin (the swim case's [c/3, d/2] put the ankle 2.1 m upstream) is one line
    naming the key and the remedy (a warning: the run goes on)."""
    base = parse_case(STIFF, "<stiff>")
    x0, y0 = base.fin.root
    mid = y0 + base.fin.height / 2
    a = with_values(base, {"fin.pivot": {"along": 0.33}})
    assert a.fin.pivot == pytest.approx((x0 + 0.33 * 0.8, mid))
    b = with_values(base, {"fin.pivot": {"from_root": [0.1, 0.002]}})
    assert b.fin.pivot == pytest.approx((x0 + 0.1, mid + 0.002))
    assert pivot_warning(a) is None and pivot_warning(b) is None
    far = with_values(base, {"fin.pivot": [0.8 / 3, base.fin.height / 2]})
    w = pivot_warning(far)
    assert w and "fin.pivot" in w and "along" in w, w
    # just over a length behind the tip warns, just under does not
    assert pivot_warning(with_values(base, {"fin.pivot": {"from_root": [1.61, 0.0]}})) is not None
    assert pivot_warning(with_values(base, {"fin.pivot": {"from_root": [1.59, 0.0]}})) is None
    assert pivot_warning(with_values(base, {"fin.pivot": {"from_root": [0.4, -0.81]}})) is not None


def test_the_free_wake_converges_in_steps_and_in_its_core(monkeypatch):
    """A-5L in the seed kick with a free wake that rolls up (two cycles): at one core (Krasny's
    delta of 128 steps a cycle), the mean thrust's change from 64 to 128 steps is over twice
    its change from 128 to 256 (measured: 0.224 and 0.063 N/m, order 1.8); at 128 steps, with
    the core halved and halved again, the changes shrink (0.043, 0.032, 0.0025 N/m from twice
    the core down) and stay below 0.1 % of the thrust; and the wake's roll-up takes a little
    thrust, more than 0.2 % and less than 3 % of the prescribed wake's (measured: 1.2 % over two
    cycles, 1.6 % over four; at a small kick the two are the same, as tested above)."""
    from fincli.config import load_case
    from fincli.flow import wake as wk
    from fincli.runs import prepare

    case = load_case(ROOT / "configs" / "A-5L.yaml", {"swim": {"wake": "free", "cycles": 2}})
    s = prepare(case, ROOT / "meshes", water=False).system

    runs = {}

    def thrust(steps, core):
        if (steps, core) not in runs:                # (128 steps at the default core serves both series)
            monkeypatch.setattr(wk, "CORE", core)
            runs[steps, core] = swim.run(s, case=with_values(case, {"swim.steps_per_cycle": steps}))[1]["mean_thrust"]
        return runs[steps, core]

    by_steps = [thrust(n, 0.5 * n / 128) for n in (64, 128, 256)]
    d = np.abs(np.diff(by_steps))
    assert d[0] > 2 * d[1], by_steps
    by_core = [thrust(128, c) for c in (1.0, 0.5, 0.25, 0.125)]
    d = np.abs(np.diff(by_core))
    assert d[0] > d[1] > d[2] and d.max() < 1e-3 * by_core[1], by_core
    monkeypatch.setattr(wk, "CORE", 0.5)
    pre = swim.run(s, case=with_values(case, {"swim.wake": "prescribed", "swim.steps_per_cycle": 128}))[1]
    assert 0.002 < 1 - by_core[1] / pre["mean_thrust"] < 0.03



def test_a_glide_holds_the_fin_and_gives_the_thin_aerofoils_lift(stiff):
    """swim.kinematics.frequency 0: the fin held at the pitch amplitude in the stream, from rest
    until two spells of 10 chords agree. The rigid strip at 2 deg after 40 chords: C_L = 2 pi
    alpha within 0.5 % (measured: 0.12 %; the last two spells extrapolated over Wagner's 1 / t tail,
    without which it is 1.4 % low), opposite in sign to
    the pitch (as the kick's pitch and lift are signed), no drag but round-off, no span efficiency (a strip
    of infinite span), no efficiency and no warning; with a heave it is refused in one line."""
    out, a, case = kick(stiff, 0.0, pitch=2.0)
    assert a["glide"] and a["regime"] == "glide" and swim.regime_line(a, {"force": "N", "power": "W"}) is None
    assert -a["lift_coefficient"] == pytest.approx(2 * np.pi * np.radians(2.0), rel=5e-3)
    assert abs(a["induced_drag_coefficient"]) < 1e-3 * abs(a["lift_coefficient"])
    assert np.isnan(a["span_efficiency"]) and np.isnan(a["efficiency"])
    with pytest.raises(swim.SwimError, match="heave_amplitude must be 0"):
        kick(stiff, 0.0, heave=0.01, pitch=2.0)
