"""fin swim in 3D (the plate's vortex lattice, `flow.lattice`, `flow.stream3d`) against
independent values: the Biot-Savart law; the steady lift slope of rectangular wings against
Tuck's lifting-surface values, at low aspect ratio slender-wing theory and, extrapolated in
aspect ratio, 2 pi; an elliptic wing's induced drag; heave and a sudden start of
high-aspect-ratio plates extrapolated to Theodorsen, Garrick and Wagner, slender ones against
Lighthill's elongated-body theory; a disk's added mass against the 3D pool's; symmetry; and the
flexible plate's energy balance, resonance, convergence and command."""

from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from fincli import swim
from fincli.config import load_case, with_values
from fincli.dynamic import Motion
from fincli.flow import lattice as lat
from fincli.flow import reference as ref
from fincli.flow import stream3d as s3
from fincli.flow.lattice import Lattice
from fincli.runs import prepare

from conftest import fin

ROOT = Path(__file__).resolve().parents[1]
A4 = ROOT / "configs" / "3d" / "A-4L.yaml"
ALPHA = np.radians(1.0)


def rectangle(aspect: float, c: float = 1.0) -> list:
    b = aspect * c
    return [[0.0, -b / 2], [0.0, b / 2], [c, b / 2], [c, -b / 2]]


def slope(aspect: float, n_chord: int = 6, n_span: int = 16) -> float:
    L = Lattice.of(rectangle(aspect), n_chord, n_span)
    return s3.steady(L, ALPHA)["lift"] / (0.5 * L.planform_area * ALPHA)


def span_efficiency(outline, aspect: float, n_chord: int = 8, n_span: int = 64) -> float:
    """C_L^2 / (pi AR C_D) of the steady lattice (the near-field drag, the leading-edge suction in
    it)."""
    L = Lattice.of(outline, n_chord, n_span)
    r = s3.steady(L, ALPHA)
    q = 0.5 * L.planform_area
    return (r["lift"] / q) ** 2 / (np.pi * aspect * r["drag"] / q)


def shipped_rigid(steps_per_cycle: int) -> s3.Stream3D:
    """The shipped planform's lattice (6 x 12 rings) held rigid in its config's seed kick."""
    case = load_case(A4)
    L = Lattice.of(np.asarray(case.fin.planform.outline, float), 6, 12)
    k = swim.kick(case)
    pivot = np.array([*case.fin.pivot, 0.0])
    return s3.Stream3D(s3.rigid(L), L, Motion.of(k), pivot, pivot, case.swim.speed, case.water_density,
                       1 / (k.frequency * steps_per_cycle))


def tuck(aspect: float) -> float:
    """Tuck (1993)'s large-aspect-ratio expansion of a rectangular flat wing's lift slope, which
    reproduces his Table 1 (4.83848 at AR 10, 5.43349 at AR 20) to six digits."""
    A = aspect
    return 2 * np.pi - np.pi / A * (np.log(A) + 2.5620) + 1.404 / A ** 2 * (np.log(A) + 3.645)


def test_biot_savart_of_a_segment():
    """A segment from (0, 0, -1) to (0, 0, 2) at (1, 0, 0): G / (4 pi d) (cos t1 - cos t2) along +y,
    and nothing on its own line."""
    A, B = np.array([[0.0, 0.0, -1.0]]), np.array([[0.0, 0.0, 2.0]])
    v = lat.velocity(np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.5]]), A, B, np.array([2.0]), 1e-6)
    assert v[0] == pytest.approx([0.0, 2.0 / (4 * np.pi) * (1 / np.sqrt(2) + 2 / np.sqrt(5)), 0.0], rel=1e-9)
    assert np.all(v[1] == 0.0)


@pytest.mark.parametrize("aspect, value", [(4, tuck(4)), (8, tuck(8)), (10, 4.83848), (20, 5.43349)])
def test_steady_lift_slope_against_tuck(aspect, value):
    """Rectangular flat wings: within 2 % of Tuck's lifting-surface slope, his table's at AR 10
    and 20 and his expansion's at 8 and 4 (measured: 0.05 % from AR 8 up, 0.34 % at AR 4, where
    the expansion's next term is not known)."""
    assert slope(aspect) == pytest.approx(value, rel=0.02)


def test_low_aspect_ratio_slope_approaches_slender_wing_theory():
    """As the span shrinks, a rectangular wing's slope tends to slender-wing theory's pi AR / 2
    (R. T. Jones, NACA Report 835, 1946) from below: the ratio rises with every halving of AR from
    1 to 0.125 and is within 0.5 % of one at AR 0.25 (measured: 0.9295, 0.9848, 0.9971, 0.9993)."""
    A = np.array([1.0, 0.5, 0.25, 0.125])
    r = np.array([slope(a) for a in A]) / (np.pi * A / 2)
    assert np.all(np.diff(r) > 0) and np.all(r < 1), r
    assert r[2] == pytest.approx(1.0, abs=5e-3), r


def test_lift_slope_extrapolates_to_two_pi():
    """Aspect ratios 8, 16, 32, 64 (a finite wing stays well below 2 pi: 5.95 at 64), fitted by the
    form of the large-aspect-ratio expansion, a + (b + c ln A) / A: a within 1 % of 2 pi
    (measured: 0.2 %)."""
    A = np.array([8.0, 16.0, 32.0, 64.0])
    y = np.array([slope(a) for a in A])
    assert y[-1] < 0.96 * 2 * np.pi
    a0 = np.linalg.lstsq(np.column_stack([np.ones(4), 1 / A, np.log(A) / A]), y, rcond=None)[0][0]
    assert a0 == pytest.approx(2 * np.pi, rel=0.01)


def test_induced_drag_of_an_elliptic_wing():
    """The elliptic planform of aspect ratio 8 loads elliptically: its span efficiency C_L^2 /
    (pi AR C_D) (the near-field drag, the leading-edge suction in it) within 2 % of 1, closer
    with more strips (measured: 1.025, 1.019, 1.015 at 16, 32, 64: the curved tips converge
    slowly); a rectangular wing of the same aspect ratio falls below it (0.97)."""
    c0 = 1.0
    b = 2 * np.pi * c0                                  # AR = b^2 / (pi b c0 / 4) = 8
    t = np.linspace(0, np.pi, 65)
    z, half = -0.5 * b * np.cos(t), 0.5 * c0 * np.sin(t)
    outline = np.vstack([np.column_stack([0.5 - half, z]), np.column_stack([0.5 + half, z])[::-1][1:-1]])

    e = span_efficiency(outline, 8.0)
    assert e == pytest.approx(1.0, abs=0.02)
    assert abs(e - 1) < abs(span_efficiency(outline, 8.0, n_span=16) - 1)
    assert span_efficiency(rectangle(8.0), 8.0) < 0.99


def test_induced_drag_of_rectangular_wings_tends_to_slender_wing_theory():
    """A slender wing's trailing sheet is the cross-flow plate's, elliptically loaded, so its
    induced drag is C_L^2 / (pi AR) whatever its planform (R. T. Jones, NACA Report 835, 1946):
    the rectangle's span efficiency within 1e-3 of 1 at AR 1/4 and 1, and falling as the span
    grows beyond (measured: 0.9999, 0.9998, 0.9991, 0.9934, 0.9713 at AR 1/4, 1, 2, 4, 8)."""
    got = np.array([span_efficiency(rectangle(a), a, 6, 16) for a in (0.25, 1.0, 2.0, 4.0, 8.0)])
    assert np.all(np.abs(got[:2] - 1) < 1e-3), got
    assert np.all(np.diff(got[1:]) < 0), got


def _rigid(aspect, n_chord, motion, dt, n_span=12, U=1.0, rho=1000.0):
    L = Lattice.of(rectangle(aspect), n_chord, n_span)
    return s3.Stream3D(s3.rigid(L), L, motion, np.zeros(3), np.zeros(3), U, rho, dt)


def test_sudden_start_reaches_the_steady_lattice():
    """Stepped at a fixed pitch for 100 chords, a plate of aspect ratio 4 settles on the steady
    lattice's lift and induced drag (one solve with a wake of 1e4 chords): within 0.5 % and 1 %;
    the reported normal force (Kutta-Joukowski's) and the plate's loads agree at every step to
    1e-4 (measured: 3.5e-6; not to round-off: the loads, linear in the unknowns, leave out the
    bound rings' own velocity and take the newest wake stretch's pull with the trailing edge's
    circulation of the step before)."""
    s = _rigid(4, 6, s3.Held(-ALPHA), 0.25)
    out = [s.step() for _ in range(400)]
    st = s3.steady(s.lattice, ALPHA, 1.0, 1000.0)
    assert out[-1]["lift"] == pytest.approx(st["lift"], rel=0.005)
    assert -out[-1]["thrust"] == pytest.approx(st["drag"], rel=0.01)
    for o in out[::40]:
        assert o["normal_on_plate"] == pytest.approx(o["normal_kj"], rel=1e-4)


def test_the_plates_loads_are_the_reported_normal_force_on_the_shipped_planform():
    """On the shipped planform, whose widening sides sweep the rings, the lattice held rigid in
    the seed kick: the normal force the plate feels (the segments' forces made linear) and the
    reported Kutta-Joukowski normal force agree at every step to 2e-3 of the peak (measured:
    6e-4; unsteady Bernoulli on each ring, which misses the stream across a swept line, was 5 %
    off)."""
    s = shipped_rigid(64)
    out = [s.step() for _ in range(2 * 64)]
    b = np.array([o["normal_on_plate"] for o in out])
    kj = np.array([o["normal_kj"] for o in out])
    assert np.abs(b - kj).max() < 2e-3 * np.abs(kj).max()


def _richardson(run):
    """The lattice converges at first order in its ring size (measured, bench/swim.py): the
    value at 6 and 12 rings along the chord extrapolated to none."""
    return 2 * np.asarray(run(12)) - np.asarray(run(6))


def _to_infinite_span(values):
    A = np.array([8.0, 16.0, 32.0, 64.0])
    return np.linalg.lstsq(np.column_stack([np.ones(4), 1 / A, np.log(A) / A]), np.array(values), rcond=None)[0][0]


def test_heave_extrapolates_to_theodorsen_and_garrick():
    """Rigid plates of aspect ratio 8, 16, 32, 64 heaving by 0.01 c at k = 0.5: lift amplitude,
    mean thrust, efficiency and the leading-edge suction (all of the thrust, in pure heave),
    extrapolated to infinite span, within 2 % of Theodorsen's and Garrick's (measured with 12
    strips: 0.6 %, 0.5 %, 0.03 %; the suction as the thrust)."""
    c, U, rho, k, h = 1.0, 1.0, 1000.0, 0.5, 0.01
    f = k * U / (np.pi * c)
    w = 2 * np.pi * f
    spc = 64
    th = ref.harmonic(w, U, c, rho, h=-1j * h * c, alpha=0.0, a=-1.0)

    def per_span(aspect):
        def run(nc):
            s = _rigid(aspect, nc, Motion(0.0, h * c, 0.0, w), 1 / (f * spc), U=U, rho=rho)
            out = [s.step() for _ in range(3 * spc)][-spc:]
            t = np.array([o["time"] for o in out])
            lift = abs(2 * np.mean(np.array([o["lift"] for o in out]) * np.exp(-1j * w * t)))
            T, P = np.mean([o["thrust"] for o in out]), np.mean([o["power"] for o in out])
            S = np.mean([o["suction"] for o in out])
            return lift / aspect, T / aspect, T * U / P, S / aspect
        return _richardson(run)

    got = _to_infinite_span([per_span(a) for a in (8, 16, 32, 64)])
    want = np.array([abs(th["lift"]), th["thrust"], th["efficiency"], th["suction"]])
    assert got == pytest.approx(want, rel=0.02)


def test_without_suction_a_heaving_plate_makes_no_thrust():
    """A rigid rectangle of aspect ratio 2 (c 0.5 m, U 1 m/s) heaving 0.01 c at k = 0.5, 4 x 16
    rings (the split of thrust into pressure and suction does not depend on the lattice: at 8 x 32
    the same): a flat plate in pure heave has its normal across the stream, so all its thrust is the
    leading-edge suction (Garrick: T = S - L alpha, alpha = 0); without suction its thrust is under
    2 % of the thrust with it (measured: nil; when only the first row's in-plane forces were the
    suction, 16 % stayed), and the reported suction is the thrust (1e-9)."""
    c, U, rho, k, h = 0.5, 1.0, 1000.0, 0.5, 0.01
    f = k * U / (np.pi * c)
    spc = 32

    def run(suction):
        L = Lattice.of(rectangle(2, c), 4, 16)
        s = s3.Stream3D(s3.rigid(L), L, Motion(0.0, h * c, 0.0, 2 * np.pi * f), np.zeros(3), np.zeros(3), U, rho,
                        1 / (f * spc), suction=suction)
        out = [s.step() for _ in range(3 * spc)][-spc:]
        return np.mean([o["thrust"] for o in out]), np.mean([o["suction"] for o in out])

    (T_on, S_on), (T_off, _) = run(True), run(False)
    assert T_on > 0 and abs(T_off) < 0.02 * T_on
    assert S_on == pytest.approx(T_on, rel=1e-9)


def test_slender_plates_swim_as_lighthills_elongated_body():
    """Rigid rectangles of small span b heaving 0.01 c at k = 0.5, against Lighthill's elongated-body
    theory (J. Fluid Mech. 9, 1960: mean thrust (m / 2) <h_t^2 - U^2 h_x^2> and power
    m U <h_t (h_t + U h_x)> at the trailing edge, m = rho pi b^2 / 4): in pure heave at AR 1/8 the
    thrust and power within 0.5 % and the efficiency within 0.005 of its 1/2 (measured: 0.04 %,
    0.05 %, 1e-4); with a pitch of 0.5 deg lagging the heave by 90 deg (the seed study's feathered
    kick) the distance falls with each halving of AR from 1/4 to 1/16, and the first-order
    extrapolation to no span is within 2 % (measured: thrust +1.0 %, power +0.3 %, efficiency
    +0.6 %). The low-aspect-ratio end of the plate's unsteady forces, as Theodorsen and Garrick
    are the high one."""
    c, U, rho, k = 1.0, 1.0, 1000.0, 0.5
    f = k * U / (np.pi * c)
    w, spc = 2 * np.pi * f, 64

    def ratios(aspect, pitch, psi):
        mo = Motion(np.radians(pitch), 0.01 * c, np.radians(psi), w)
        s = _rigid(aspect, 8, mo, 1 / (f * spc), n_span=8, U=U, rho=rho)
        out = [s.step() for _ in range(4 * spc)][-spc:]
        t = np.array([o["time"] for o in out])
        T, P = np.mean([o["thrust"] for o in out]), np.mean([o["power"] for o in out])
        m = rho * np.pi * (aspect * c) ** 2 / 4
        ht, hx = mo.heave(t, 1) + mo.theta(t, 1) * c, mo.theta(t)
        TL, PL = m * np.mean(0.5 * ht ** 2 - 0.5 * U ** 2 * hx ** 2), m * U * np.mean(ht * (ht + U * hx))
        return np.array([T / TL, P / PL, (T * U / P) / (TL * U / PL)])

    heave = ratios(0.125, 0.0, 0.0)
    assert np.all(np.abs(heave[:2] - 1) < 5e-3), heave
    assert abs(0.5 * heave[2] - 0.5) < 5e-3, heave
    r = np.array([ratios(a, 0.5, -90.0) for a in (0.25, 0.125, 0.0625)])
    assert np.all(np.diff(np.abs(r - 1), axis=0) < 0), r
    assert np.all(np.abs(2 * r[2] - r[1] - 1) < 0.02), r


def test_free_wake_equals_the_prescribed_one_at_small_amplitude():
    """The lattice's free wake (its rows moved by the stream and the velocity the rings and the
    wake induce) runs, and for a rigid rectangle of aspect ratio 4 heaving 0.01 c at k = 0.5 its
    lift amplitude, mean thrust and power are the prescribed wake's within 1e-3 (measured: 8e-5,
    8e-5, 1e-4)."""
    c, U, rho, k, h = 1.0, 1.0, 1000.0, 0.5, 0.01
    f = k * U / (np.pi * c)
    w, spc = 2 * np.pi * f, 32

    def run(free):
        L = Lattice.of(rectangle(4), 4, 8)
        s = s3.Stream3D(s3.rigid(L), L, Motion(0.0, h * c, 0.0, w), np.zeros(3), np.zeros(3), U, rho, 1 / (f * spc),
                        free_wake=free)
        out = [s.step() for _ in range(3 * spc)][-spc:]
        t = np.array([o["time"] for o in out])
        lift = abs(2 * np.mean(np.array([o["lift"] for o in out]) * np.exp(-1j * w * t)))
        return np.array([lift, np.mean([o["thrust"] for o in out]), np.mean([o["power"] for o in out])]), s

    (pre, s_pre), (free, s_free) = run(False), run(True)
    assert free == pytest.approx(pre, rel=1e-3)
    assert np.abs(s_free.wake_pts[1:] - s_pre.wake_pts[1:]).max() > 1e-6      # the free wake did move


def test_sudden_start_approaches_wagner():
    """Plates of aspect ratio 8 to 64 started at 1 deg: lift / (pi rho U^2 c alpha) per span at 2,
    5 and 10 semichords of travel, extrapolated to infinite span, within 2 % of Wagner's
    (measured with 12 strips: 0.7 % at most)."""
    dt, marks = 0.05, (2.0, 5.0, 10.0)

    def per_span(aspect):
        def run(nc):
            s = _rigid(aspect, nc, s3.Held(-ALPHA), dt, U=1.0, rho=1.0)
            out = [s.step()["lift"] for _ in range(int(round(5.0 / dt)))]
            return [out[int(round(m * 0.5 / dt)) - 1] / (np.pi * ALPHA * aspect) for m in marks]
        return _richardson(run)

    got = _to_infinite_span([per_span(a) for a in (8, 16, 32, 64)])
    want = np.array([ref.wagner(m)[0] for m in marks])
    assert got == pytest.approx(want, rel=0.02)


@pytest.mark.xdist_group("disk")     # one worker solves the fine disk for both
def test_slow_stream_added_mass_against_the_3d_pool(disk_added_mass):
    """A rigid disk (radius 0.1 m) heaving at 20 Hz in a 0.01 m/s stream: the lift's part in phase
    with the acceleration is its added mass; the 3D pool's (the same disk in a 1 m cube,
    incompressible water, `plate.reference.rigid_added_mass`) within 3 % (measured: the lattice
    0.4 % below 8 rho a^3 / 3, the pool 1.6 % below)."""
    from fincli.plate import reference as pref

    a, rho = 0.1, 1000.0
    t = np.linspace(0, 2 * np.pi, 65)[:-1]
    L = Lattice.of(np.column_stack([a + a * np.cos(t), a * np.sin(t)]), 12, 12)
    f, h, spc = 20.0, 1e-4, 64
    w = 2 * np.pi * f
    s = s3.Stream3D(s3.rigid(L), L, Motion(0.0, h, 0.0, w), np.zeros(3), np.zeros(3), 0.01, rho, 1 / (f * spc))
    out = [s.step() for _ in range(3 * spc)][-spc:]
    tt = np.array([o["time"] for o in out])
    lift = 2 * np.mean(np.array([o["lift"] for o in out]) * np.exp(-1j * w * tt))
    acc = -w ** 2 * (-1j * h)
    m_lattice = -(lift * np.conj(acc)).real / abs(acc) ** 2
    pool = disk_added_mass(fin_size=0.025, edge_refine=32, edge_slope=0.1)
    assert m_lattice == pytest.approx(pool, rel=0.03)
    assert m_lattice == pytest.approx(pref.disk_added_mass(a, rho), rel=0.02)


def test_a_symmetric_plate_in_a_symmetric_kick_has_no_side_force():
    """The shipped planform (symmetric about its centre line), rigid, in the seed kick: side force,
    roll and yaw below 1e-6 of the lift's peak."""
    s = shipped_rigid(64)
    out = [s.step() for _ in range(64)]
    lift = max(abs(x["lift"]) for x in out)
    for key in ("side_force", "roll_moment", "yaw_moment"):
        assert max(abs(x[key]) for x in out) < 1e-6 * lift, key


@pytest.fixture(scope="module")
def a4():
    # 6 rings along the chord (the default 8) keep the suite's time; the checks hold at either
    case = load_case(A4, {"mesh": {"fin_size": 0.04}, "swim": {"panels": 6}})
    return case, prepare(case, ROOT / "meshes", water=False).system


def test_the_flexible_plates_energy_balances_and_converges_in_steps(a4):
    """A-4L in 3D (6 rings along the chord, the default steps): over the last cycle the frame's and
    the water's work on the elastic motion cancel (below 1e-4 of the power), and the mean thrust
    and efficiency move by less than 1e-3 from 128 to 256 steps a cycle (measured: 6.8e-5 and
    5.1e-5) and from a wake of 40 chords to one of 80."""
    case, s = a4
    out, a, _ = swim.run(s)
    assert a["energy_residual"] < 1e-4 and abs(a["elastic_power_water"]) > 0
    fine = swim.run(s, steps=2 * a["steps_per_cycle"], cycles=a["cycles"])[1]
    for k in ("mean_thrust", "efficiency"):
        assert fine[k] == pytest.approx(a[k], rel=1e-3), k
    long = swim.run(s, case=with_values(case, {"swim.wake_length": 80.0}))[1]
    for k in ("mean_thrust", "efficiency"):
        assert long[k] == pytest.approx(a[k], rel=1e-3), k


def test_the_resonance_shows_in_the_3d_thrust(a4):
    """A small heave (1 cm) of the 3D A-4L at 0.25 m/s, the kick swept through the plate's first wet
    frequency in that stream (`swim.release`): the thrust per heave velocity squared (T / f^2,
    which for a rigid plate changes only slowly with the kick) peaks inside the sweep, within 15 %
    of the wet frequency, at more than twice its value at the sweep's start."""
    case, s = a4
    f_wet, _ = swim.release(s, 0.25, guess=0.6, periods=4, steps_per_period=64)
    base = with_values(case, {"swim.kinematics.heave_amplitude": 0.01, "swim.kinematics.pitch_amplitude": 0.0,
                              "swim.kinematics.phase": 0.0, "swim.speed": 0.25,
                              "swim.steps_per_cycle": 64, "swim.cycles": 3})
    fs = np.array([0.6, 0.8, 1.0, 1.2, 1.4]) * f_wet
    T = np.array([swim.run(s, case=with_values(base, {"swim.kinematics.frequency": float(f)}))[1]["mean_thrust"]
                  for f in fs]) / fs ** 2
    i = int(np.argmax(T))
    assert 0 < i < len(fs) - 1, (fs, T)
    assert fs[i] == pytest.approx(f_wet, rel=0.15) and T[i] > 2 * T[0], (fs, T, f_wet)


def test_swim_command_in_3d(tmp_path):
    """`fin swim` on a 3D config: the plate's forces and moments in N and N m, the side force, roll
    and yaw, the wake's rings in (x, y, z); the summary names the lattice; `fin export` writes the
    plate's mid-line and outline and the wake in 3D."""
    out = tmp_path / "r.h5"
    r = fin("swim", A4, "-o", out, "--fin-size", 0.04, "--mesh-dir", tmp_path / "meshes", "--cycles", 2,
            "--steps-per-cycle", 48)
    assert r.returncode == 0, r.stderr
    assert "lattice of" in r.stdout and "side force" in r.stdout
    with h5py.File(out) as f:
        g = f["swim"]
        assert g["thrust"].attrs["units"] == "N" and g["moment"].attrs["units"] == "N m"
        for name in ("side_force", "roll_moment", "yaw_moment"):
            assert len(g[name]) == 96, name
        assert g["wake/positions"].shape[1] == 3 and g["wake/outline"].shape[2] == 3
        assert g.attrs["reference_area"] == pytest.approx(0.406, rel=1e-9)   # the outline's area
        n_wake = g["wake/offsets"][1] - g["wake/offsets"][0]
    r = fin("export", out, "-o", tmp_path / "vtk")
    assert r.returncode == 0, r.stderr
    import meshio

    f1 = meshio.read(tmp_path / "vtk" / "A-4L-3d_swim_00001_fin.vtu")
    w1 = meshio.read(tmp_path / "vtk" / "A-4L-3d_swim_00001_wake.vtu")
    assert f1.points.shape == (33 + 9, 3) and len(f1.cells[0].data) == 32 + 8   # the mid-line and the outline
    assert w1.points.shape == (n_wake, 3)


def test_a_wide_flexible_plate_swims_as_the_2d_strip(tmp_path):
    """The elastic coupling against the 2D model: the A-4L layup as a rectangular plate of aspect
    ratio 4 (its side edges held in cylindrical bending, as the strip bends), heaving 5 cm and
    pitching 5 deg at k = 1.5 with the tip deflecting some 6 cm: its thrust per metre of span and
    its efficiency within 3 % of the 2D `fin swim` of the same layup and kick, two independent
    fluid models (measured at the default 16 x 16 rings: -1.7 % and +0.3 %; at 6 x 48 rings, the
    lattice's own error about 1 %, -2.3 % and +1.1 %). The leading-edge suction's share of the
    thrust within a factor 2 of the strip's (measured 9.5 % against 9.9 %; taken in the plane of
    the undeflected plate, the lattice's suction took in the pressure's push on the bent plate's
    slope: -2.2 %)."""
    kick = {"speed": 1.0, "steps_per_cycle": 64, "cycles": 4,
            "kinematics": {"heave_amplitude": 0.05, "pitch_amplitude": 5.0, "frequency": 0.6, "phase": -90}}
    plate = tmp_path / "plate.yaml"
    plate.write_text(yaml.safe_dump({
        "extends": str(A4), "name": "ar4", "mesh": {"fin_size": 0.04}, "pool": {"width": 7.2}, "swim": kick,
        "fin": {"planform": {"outline": rectangle(4, 0.8), "sides": "cylindrical"}}}))
    strip = tmp_path / "strip.yaml"
    strip.write_text(yaml.safe_dump({"extends": str(ROOT / "configs" / "A-4L.yaml"), "name": "strip", "swim": kick}))
    got = {}
    for name, path in (("plate", plate), ("strip", strip)):
        case = load_case(path)
        got[name] = swim.run(prepare(case, tmp_path / "meshes", water=False).system)[1]
    assert got["plate"]["mean_thrust"] / 3.2 == pytest.approx(got["strip"]["mean_thrust"], rel=0.03)
    assert got["plate"]["efficiency"] == pytest.approx(got["strip"]["efficiency"], rel=0.03)
    share = {k: v["mean_suction"] / v["mean_thrust"] for k, v in got.items()}
    assert 0.5 < share["plate"] / share["strip"] < 2.0, share


def test_a_swim_that_diverges_stops(a4, monkeypatch):
    """A run stops once the tip passes DIVERGED fin lengths (the guard against a kick far beyond
    the linear range): with the bound lowered to 5 % of the length, the shipped kick (whose tip
    deflects by 21 %) stops in its first cycle with a SwimError (one line, exit 1, at the CLI)
    naming the tip's deflection."""
    _, s = a4
    monkeypatch.setattr(swim, "DIVERGED", 0.05)
    with pytest.raises(swim.SwimError, match=r"diverged in cycle 1 .* the tip deflected by"):
        swim.run(s)


def test_the_report_swims_2d_and_3d_side_by_side_with_a_map(tmp_path):
    """fin report of A-4L swum as a strip (with each wake) and as a plate, and of a 2 x 2 sweep of
    the plate over speed and kick frequency: each model's ranking, the side-by-side row with the
    files' efficiencies and C_T, the plate's wake from the side and from above, its GIF, the
    efficiency map with each design's value; and the strip's free wake beside its prescribed
    one (each file's efficiency, how far it moved, the two wakes' picture and the free one's
    GIF), kept out of the ranking."""
    a2, a3, free = tmp_path / "A-4L.h5", tmp_path / "A-4L-3d.h5", tmp_path / "A-4L-free.h5"
    short = ["--cycles", 1, "--steps-per-cycle", 32, "--mesh-dir", tmp_path / "m"]
    assert fin("swim", ROOT / "configs" / "A-4L.yaml", "-o", a2, *short).returncode == 0
    assert fin("swim", ROOT / "configs" / "A-4L.yaml", "-o", free, "--wake", "free", *short).returncode == 0
    assert fin("swim", A4, "-o", a3, "--fin-size", 0.05, *short).returncode == 0
    (tmp_path / "base.yaml").write_text(yaml.safe_dump({"extends": str(A4), "name": "A-4L-3d", "mesh": {"fin_size": 0.05},
                                                        "swim": {"cycles": 1, "steps_per_cycle": 32, "panels": 4}}))
    (tmp_path / "map.yaml").write_text("base: base.yaml\nvary:\n  swim.speed: [1.0, 1.5]\n"
                                       "  swim.kinematics.frequency: [0.25, 0.35]\nanalyses: [swim]\n")
    r = fin("sweep", tmp_path / "map.yaml", "-o", tmp_path / "map", "--workers", 1)
    assert r.returncode == 0, r.stderr
    r = fin("report", a2, a3, free, tmp_path / "map", "-o", tmp_path / "rep")
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "rep" / "README.md").read_text()
    assert "### The 2D strip" in text and "### The 3D plate" in text and "### 2D and 3D" in text
    row = next(line for line in text.splitlines() if line.startswith("| A-4L |") and "N" not in line)
    cells = [c.strip() for c in row.strip("|").split("|")]
    with h5py.File(a2) as f, h5py.File(a3) as g:
        s2, s3 = f["swim"].attrs, g["swim"].attrs
        assert float(cells[1]) == pytest.approx(s2["efficiency"], abs=5e-4)
        assert float(cells[2]) == pytest.approx(s3["efficiency"], abs=5e-4)
        assert float(cells[4]) == pytest.approx(s3["thrust_coefficient"], abs=5e-4)
    for name in ("wake_A-4L-3d.png", "swim_A-4L-3d.gif", "swim_map_map.png"):
        assert (tmp_path / "rep" / name).stat().st_size > 20_000, name
    assert "efficiency map of `A-4L-3d`" in text
    assert text.split("### The 2D strip")[1].split("###")[0].count("| A-4L |") == 1    # the free swim not ranked
    row = next(line for line in text.split("### The free wake")[1].splitlines() if line.startswith("| A-4L |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    with h5py.File(a2) as f, h5py.File(free) as g:
        ea, eb = f["swim"].attrs["efficiency"], g["swim"].attrs["efficiency"]
        assert g["swim"].attrs["wake"] == "free" and eb != ea
        assert float(cells[1]) == pytest.approx(ea, abs=5e-4) and float(cells[2]) == pytest.approx(eb, abs=5e-4)
        assert cells[3] == f"{100 * (eb / ea - 1):+.1f} %"
    for name in ("wakes_A-4L.png", "swim_A-4L-free.gif"):
        assert (tmp_path / "rep" / name).stat().st_size > 20_000, name


def test_the_free_wake_settles_in_steps_and_in_its_core(monkeypatch):
    """A-4L in 3D in the seed kick with a free wake (6 rings along the chord, two cycles): the mean
    thrust moves by less than 0.3 % from 64 to 128 and to 256 steps a cycle (measured: +0.17 %,
    -0.11 %), and by less than 0.1 % as the segments' core goes from 2e-2 to 5e-3 of the
    smallest ring (measured: 0.04 % at most; at 2.5e-3 too); the free wake's thrust is 1 % above the
    prescribed wake's at the defaults (measured with `fin swim --wake free`: 25.65 against
    25.39 N)."""
    case = load_case(A4, {"mesh": {"fin_size": 0.04}, "swim": {"wake": "free", "cycles": 2, "panels": 6}})
    s = prepare(case, ROOT / "meshes", water=False).system

    def thrust(steps, core):
        monkeypatch.setattr(lat, "CORE", core)
        return swim.run(s, case=with_values(case, {"swim.steps_per_cycle": steps}))[1]["mean_thrust"]

    base = thrust(128, 1e-2)
    for steps in (64, 256):
        assert thrust(steps, 1e-2) == pytest.approx(base, rel=3e-3), steps
    for core in (2e-2, 5e-3):
        assert thrust(128, core) == pytest.approx(base, rel=1e-3), core


def test_a_glide_settles_on_the_steady_lattice_with_a_span_efficiency_below_one(tmp_path):
    """The shipped planform made a million times stiffer, held at 2 deg in the stream (kick
    frequency 0): its lift coefficient within 0.5 % of the steady lattice's (one solve, a wake of
    1e4 chords; measured: 3e-5); its induced drag in the Trefftz plane within 1 % of the test's
    own Glauert series of the steady lattice's trailing-edge circulation; the span efficiency at
    most 1 (Munk) and above 0.98 (the lattice's near-field sum of forces gives 1.056 here)."""
    stiff = {"orthotropic": {"E1": 2.4e16, "E2": 7.6e15, "E3": 7.6e15, "G12": 2.9e15, "G13": 2.9e15, "G23": 3.0e15,
                             "nu12": 0.25, "nu13": 0.25, "nu23": 0.25, "density": 1650}}
    path = tmp_path / "glide.yaml"
    path.write_text(yaml.safe_dump({"extends": str(A4), "name": "glide", "materials": {"stiff": stiff},
                                    "fin": {"material": "stiff"},
                                    "mesh": {"fin_size": 0.05},
                                    "swim": {"kinematics": {"frequency": 0.0, "pitch_amplitude": 2.0, "heave_amplitude": 0.0}}}))
    case = load_case(path)
    a = swim.run(prepare(case, tmp_path / "m", water=False).system)[1]
    outline = np.asarray(case.fin.planform.outline, float)
    L = Lattice.of(outline, a["panels"], a["spanwise_rings"])
    r = s3.steady(L, np.radians(2.0))
    S = case.fin.planform.area                                  # the swim's coefficients' area
    assert -a["lift_coefficient"] == pytest.approx(r["lift"] / (0.5 * S), rel=5e-3)
    b = float(np.ptp(outline[:, 1]))
    z, G = L.rings[-1, :, 1], r["G"][-1]
    theta = np.arccos(-2 * 0.5 * (z[1:] + z[:-1]) / b)
    n = np.arange(1, 9)
    A = np.linalg.lstsq(np.sin(np.outer(theta, n)), G / (2 * b), rcond=None)[0]
    aspect = b ** 2 / S
    assert a["induced_drag_coefficient"] == pytest.approx(np.pi * aspect * np.sum(n * A ** 2), rel=1e-2)
    assert 0.98 < a["span_efficiency"] <= 1.0
