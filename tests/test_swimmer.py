"""The self-propelled swimmer (`fin swim` with swim.speed: self-propelled, `swimmer`): the
cruising speed where the fin's net thrust carries the body's drag, and the kick's frequency at
an ankle power, against Garrick's heaving plate; the drag laws; bad input."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
import scipy.special as ss

from fincli import swimmer
from fincli.config import parse_case, with_values
from fincli.geometry import build_mesh
from fincli.strip.system import assemble

from conftest import fin
from test_swim import STIFF

C, RHO, H0 = 0.8, 1000.0, 0.01 * 0.8      # the rigid plate's chord [m], the water, the heave [m]
K_STAR, U_STAR = 0.5, 2.0                 # the balance the drag is chosen for: k = omega c / (2 U)


def garrick_heave(k: float, U: float) -> tuple[float, float]:
    """(mean thrust [N/m], mean power [W/m]) of a flat plate heaving h0 sin(omega t) at reduced
    frequency k = omega c / (2 U), from Theodorsen's lift and the leading-edge suction (the
    tests' own: C(k) = H1(k) / (H1(k) + i H0(k)), Hankel functions of the second kind)."""
    Ck = ss.hankel2(1, k) / (ss.hankel2(1, k) + 1j * ss.hankel2(0, k))
    w, b = 2 * k * U / C, C / 2
    hd = 1j * w * H0                                   # the heave's velocity phasor (h = H0 e^{i w t})
    lift = np.pi * RHO * b ** 2 * (w ** 2 * H0) - 2 * np.pi * RHO * U * b * Ck * hd
    A0 = -Ck * hd / U                                  # the leading-edge singularity's strength
    thrust = np.pi * RHO * C * U ** 2 * 0.5 * abs(A0) ** 2
    power = -0.5 * (lift * np.conj(hd)).real
    return thrust, power


@pytest.fixture(scope="module")
def plate():
    """The rigid plate heaving H0, friction off, a body drag K U^2 that the Garrick thrust meets
    at k = 0.5 and 2 m/s (K = T / U^2 = 0.048 N s^2/m^2, the width 1 m), the kick at 0.398 Hz."""
    T, _ = garrick_heave(K_STAR, U_STAR)
    K = T / U_STAR ** 2
    f = K_STAR * U_STAR / (np.pi * C)
    case = parse_case(STIFF + f"""
dynamic: {{kinematics: {{heave_amplitude: {H0}, pitch_amplitude: 0.0, phase: 0.0, frequency: {f}}}}}
swimmer: {{drag: {{coefficient: {K}}}, fin_width: 1.0, mass: 75.0}}
""", "<plate>", {"swim": {"speed": "self-propelled", "cycles": 3}})
    return assemble(case, build_mesh(case), water=False), K, f


def test_cruise_meets_garricks_balance(plate):
    """In pure heave Garrick's thrust (pi rho c / 2) |C(k)|^2 omega^2 h0^2 meets K U^2 at one k*
    (here 0.5), so the cruise is U* = omega c / (2 k*) = 2 m/s: within 1 % (measured 5e-5), the
    balance residual below 2e-3, from a start at 1 m/s; the swimmer's figures are the swim's."""
    sys_, K, f = plate
    out, a, tm, n = swimmer.cruise(sys_, sys_.case)
    assert a["speed"] == pytest.approx(U_STAR, rel=0.01)
    assert abs(a["balance_residual"]) < 2e-3
    assert a["body_drag"] == pytest.approx(K * a["speed"] ** 2)
    assert a["distance_per_kick"] == pytest.approx(a["speed"] / f)
    assert a["cost_of_transport"] == pytest.approx(a["mean_power"] / a["speed"])
    assert a["cost_of_transport_per_kg"] == pytest.approx(a["cost_of_transport"] / 75.0)
    assert a["froude_efficiency"] == pytest.approx(a["body_drag"] * a["speed"] / a["mean_power"])
    assert a["trials"] == n and 2 <= n <= 8


def test_a_power_sets_the_kick_and_the_speed(plate):
    """At an ankle power P the heaving plate cruises at the same k* for any frequency, so
    U* = (2 P / (C_P(k*) rho c))^(1/3): P chosen as Garrick's power at 2 m/s and k* (0.398 Hz),
    the kick started at 0.3 Hz finds U* within 1 % and the frequency within 1 % (measured 1.4e-4
    and 3.1e-4, in 7 swims); the power is met within 2e-3."""
    sys_, K, f = plate
    _, P = garrick_heave(K_STAR, U_STAR)
    case = with_values(sys_.case, {"dynamic.kinematics.frequency": 0.3})
    out, a, tm, n, ran = swimmer.at_power(sys_, case, P)
    CP = P / (0.5 * RHO * U_STAR ** 3 * C)
    assert a["speed"] == pytest.approx((2 * P / (CP * RHO * C)) ** (1 / 3), rel=0.01)
    assert a["frequency"] == pytest.approx(f, rel=0.01)
    assert abs(a["power_residual"]) < 2e-3 and a["target_power"] == P


def test_speed_rises_with_the_kick_and_a_table_law_matches_the_coefficient(plate):
    """The heaving plate's cruise is at one k*: a kick 1.3 times as fast swims 1.3 times as fast
    (within 1 %; coarse steps, as both are compared alike); a drag table of the same law
    (K U^2 at 0.25 m/s steps, interpolated monotonically) gives the same speed within 0.5 %."""
    sys_, K, f = plate
    coarse = {"swim.cycles": 3, "swim.steps_per_cycle": 64}
    slow = swimmer.cruise(sys_, with_values(sys_.case, coarse))[1]
    fast = swimmer.cruise(sys_, with_values(sys_.case, {**coarse, "dynamic.kinematics.frequency": 1.3 * f}))[1]
    assert fast["speed"] / slow["speed"] == pytest.approx(1.3, rel=0.01)
    table = [[u, K * u * u] for u in np.arange(0.25, 4.01, 0.25)]
    tab = swimmer.cruise(sys_, with_values(sys_.case, {**coarse, "swimmer.drag": {"table": table}}))[1]
    assert tab["speed"] == pytest.approx(slow["speed"], rel=5e-3)


def test_the_drag_laws():
    """The coefficient law is K U^2; a table is met at its rows, monotone between them, D ~ U^2
    below its first row and beyond its last up to 1.5 times its top speed, and refused further."""
    from fincli.config import Swimmer

    s = Swimmer(drag_table=((0.5, 5.0), (1.0, 24.0), (2.0, 90.0)))
    assert [s.drag(u) for u in (0.5, 1.0, 2.0)] == pytest.approx([5.0, 24.0, 90.0])
    u = np.linspace(0.05, 3.0, 200)
    d = np.array([s.drag(x) for x in u])
    assert np.all(np.diff(d) > 0)
    assert s.drag(0.25) == pytest.approx(5.0 / 4) and s.drag(3.0) == pytest.approx(90.0 * 2.25)
    with pytest.raises(ValueError):
        s.drag(3.01)
    assert Swimmer(drag_coefficient=25.0).drag(1.2) == pytest.approx(36.0)


SP = "swim: {speed: self-propelled}\n"
BAD = [(SP + "swimmer: {drag: {coefficient: -25}, fin_width: 0.7}\n", "swimmer.drag.coefficient", "> 0"),
       (SP + "swimmer: {drag: {table: [[1.0, 20], [0.5, 8]]}, fin_width: 0.7}\n", "swimmer.drag.table[1][0]",
        "increase"),
       (SP + "swimmer: {drag: {coefficient: 25}}\n", "swimmer.fin_width", "required in 2D"),
       (SP + "swimmer: {fin_width: 0.7}\n", "swimmer.drag", "required"),
       (SP + "swimmer: {drag: {coefficient: 25, table: [[1, 2], [2, 3]]}, fin_width: 0.7}\n", "swimmer.drag", "one of"),
       ("swim: {speed: self-propelled, power: -5}\nswimmer: {drag: {coefficient: 25}, fin_width: 0.7}\n", "swim.power",
        "> 0"),
       ("swim: {speed: 1.0, power: 50}\nswimmer: {drag: {coefficient: 25}, fin_width: 0.7}\n", "swim.power",
        "self-propelled"),
       ("swim: {speed: fast}\n", "swim.speed", "self-propelled")]


@pytest.mark.parametrize("text,key,words", BAD)
def test_bad_swimmer_input_is_one_line(tmp_path, text, key, words):
    """A negative coefficient, a table whose speeds do not increase, a 2D swimmer without its fin
    width, no drag, two drag laws, a negative power, a power at a prescribed speed, a speed that
    is a word: one line naming the key, exit 2, no file."""
    cfg = tmp_path / "c.yaml"
    cfg.write_text(f"extends: {STIFF_FILE(tmp_path)}\n" + text)
    r = fin("swim", cfg, "-o", tmp_path / "x.h5")
    assert r.returncode == 2 and key in r.stderr and words in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "x.h5").exists()


def STIFF_FILE(d):
    p = d / "stiff.yaml"
    p.write_text(STIFF)
    return p


def test_swim_command_self_propelled_and_a_drag_no_speed_balances(tmp_path):
    """`fin swim --self-propelled` writes the cruise's attributes and prints them (2D: the strip
    times the fin's width, said so), and `fin report` ranks it by its speed beside Zamparo's
    monofin swimmers; a body drag the fin cannot carry is one line with the largest margin,
    exit 1, no file."""
    base = STIFF_FILE(tmp_path)
    cfg = tmp_path / "sp.yaml"
    cfg.write_text(f"extends: {base}\nmesh: {{fin_size: 5.8e-3}}\n"
                   f"dynamic: {{kinematics: {{heave_amplitude: 0.1, pitch_amplitude: 0, phase: 0, frequency: 1.0}}}}\n"
                   "swim: {cycles: 2, steps_per_cycle: 32}\nswimmer: {drag: {coefficient: 25.0}, fin_width: 0.7, "
                   "mass: 75}\n")
    out = tmp_path / "r.h5"
    r = fin("swim", cfg, "--self-propelled", "-o", out, "--mesh-dir", tmp_path)
    assert r.returncode == 0, r.stderr
    assert "self-propelled" in r.stdout and "times fin_width 0.7 m" in r.stdout and "trial 1:" in r.stderr
    with h5py.File(out) as f:
        a = f["swim"].attrs
        for k in ("speed", "frequency", "strouhal", "reduced_frequency", "mean_power", "distance_per_kick",
                  "cost_of_transport", "cost_of_transport_per_kg", "froude_efficiency", "balance_residual"):
            assert np.isfinite(a[k]), k
        assert a["mean_power"] == pytest.approx(0.7 * a["mean_power_per_metre"])
        assert abs(a["balance_residual"]) < 2e-3
        speed = float(a["speed"])
    r = fin("report", out, "-o", tmp_path / "rep")
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "rep" / "README.md").read_text()
    assert "### The swimmer: how fast each fin swims (2D)" in text and "Zamparo et al. 2006" in text
    row = next(line for line in text.splitlines() if line.startswith("| 1 |"))
    assert float(row.split("|")[3]) == pytest.approx(speed, abs=5e-4)
    cfg.write_text(cfg.read_text().replace("coefficient: 25.0", "coefficient: 1.0e5"))
    r = fin("swim", cfg, "--self-propelled", "-o", tmp_path / "none.h5", "--mesh-dir", tmp_path)
    assert r.returncode == 1, r.stderr
    assert "never reaches the body's drag between 0.1 and 5 m/s; largest margin" in r.stderr, r.stderr
    assert not (tmp_path / "none.h5").exists()


def test_the_shipped_swimmer_is_taken_by_file(tmp_path):
    """configs/swimmer.yaml is every shipped case's swimmer (`swimmer: swimmer.yaml` in both bases):
    the passive drag 25 U^2 of the literature it cites, 75 kg; a case's own key overrides one of it;
    a swimmer file that is not there is one line naming the key."""
    from pathlib import Path

    from fincli.config import ConfigError, load_case

    root = Path(__file__).resolve().parents[1]
    for p in (root / "configs" / "A-5L.yaml", root / "configs" / "3d" / "A-4L.yaml"):
        s = load_case(p).swimmer
        assert s.drag(1.0) == pytest.approx(25.0) and s.mass == 75.0
    own = tmp_path / "own.yaml"
    own.write_text(f"extends: {root / 'configs' / 'A-5L.yaml'}\nswimmer: {{mass: 60}}\n")
    s = load_case(own).swimmer
    assert s.mass == 60.0 and s.drag_coefficient == 25.0
    own.write_text(f"extends: {root / 'configs' / 'A-5L.yaml'}\nswimmer: nobody.yaml\n")
    with pytest.raises(ConfigError, match="swimmer.*nobody.yaml"):
        load_case(own)


def _cruise_study(d, name: str, k: float, c: float, freqs) -> None:
    """A self-propelled sweep's folder as `fin sweep` writes it, for a fin whose ankle power is
    k f^3 [W] and whose cruise is c f [m/s] at kick frequency f."""
    import yaml

    d.mkdir()
    (d / "cases").mkdir()
    rows = ["id,status,swim.speed,swim.kinematics.frequency,swim_thrust,swim_net_thrust,swim_power,swim_efficiency,"
            "strouhal,swim_tip_peak,speed,cost_of_transport,distance_per_kick,flags"]
    for i, f in enumerate(freqs):
        U, P = c * f, k * f ** 3
        rows.append(f"{i},ok,self-propelled,{f},10,8,{P},0.7,0.3,0.1,{U},{P / U},{U / f},")
        (d / "cases" / f"{i}.yaml").write_text(yaml.safe_dump({"name": f"{name}-d{i}", "swimmer": {"mass": 75.0}}))
    (d / "designs.csv").write_text("\n".join(rows) + "\n")
    (d / "study.yaml").write_text(yaml.safe_dump({"base": f"../{name}.yaml"}))


def test_cruise_sweeps_rank_the_fins_at_one_power(tmp_path):
    """The shipped cruise sweeps are self-propelled studies (their designs give speed, cost and
    distance a kick), and `fin report` on such sweeps draws speed against kick frequency with
    the iso-power curves and ranks the fins by the speed each gives at one ankle power: for fins
    whose power is k f^3 and cruise c f, the speed there is c (P / k)^(1/3), which the log-P
    interpolation between sweep points gives exactly."""
    from pathlib import Path

    from fincli.report import cruise
    from fincli.study.spec import load_study

    root = Path(__file__).resolve().parents[1]
    st = load_study(root / "configs" / "studies" / "A-5L-cruise.yaml")
    assert st.self_propelled and {"speed", "cost_of_transport", "distance_per_kick"} <= set(st.metrics)
    assert not load_study(root / "configs" / "studies" / "A-5L-swim.yaml").self_propelled
    fins = {"X-3L": (400.0, 4.0), "Y-3L": (900.0, 4.5)}
    freqs = [0.15, 0.2, 0.25, 0.3, 0.35]
    for name, (k, c) in fins.items():
        _cruise_study(tmp_path / f"{name}-cruise", name, k, c, freqs)
    curves = [cruise.study_cruise_curve(tmp_path / f"{n}-cruise") for n in fins]
    power, levels = cruise.power_levels(curves)
    lo, hi = 900.0 * 0.15 ** 3, 400.0 * 0.35 ** 3                # the range both fins reach
    assert lo <= power <= hi and len(levels) == 5
    assert 400.0 * 0.15 ** 3 < min(levels) and max(levels) < 900.0 * 0.35 ** 3       # within what either reaches
    for cv, (k, c) in zip(curves, fins.values()):
        q = cruise.at_power(cv, power)
        assert q["U"] == pytest.approx(c * (power / k) ** (1 / 3), rel=1e-12)
        assert q["f"] == pytest.approx((power / k) ** (1 / 3), rel=1e-12)
        assert cruise.at_power(cv, 2 * 400.0 * 0.35 ** 3 + 900.0) is None      # beyond the sweep
    r = fin("report", *[tmp_path / f"{n}-cruise" for n in fins], "-o", tmp_path / "rep")
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "rep" / "README.md").read_text()
    assert "![speed against kick frequency](cruise_frequency.png)" in text
    assert (tmp_path / "rep" / "cruise_frequency.png").stat().st_size > 10_000
    assert f"By the speed at one ankle power, {power:g} W" in text
    ranked = [line.split("|")[2].strip() for line in text.splitlines() if line.startswith(("| 1 |", "| 2 |"))]
    speeds = {n: c * (power / k) ** (1 / 3) for n, (k, c) in fins.items()}
    assert ranked == sorted(speeds, key=lambda n: -speeds[n])
    assert "C_T and efficiency against St" not in text                # a cruise sweep is no C_T curve
