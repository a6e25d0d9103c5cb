"""Every documented value of the swim's options runs through the config, in 2D and in 3D, and
gives a number that is checked: `swim.wake` (free against prescribed at a small kick),
`swim.friction` (ITTC 1957's line, computed here, or none), `swim.leading_edge_suction` (the
thrust without it is the thrust with it less its suction) and `swim.panels` (auto is the
documented count; a whole number is that many, and the thrust moves little)."""

import math
from pathlib import Path

import numpy as np
import pytest

from fincli import swim
from fincli.config import load_case, with_values
from fincli.runs import prepare

ROOT = Path(__file__).resolve().parents[1]
# The seed kick a hundred times smaller: the free wake's own motion is then of second order.
SMALL = {"dynamic.kinematics.heave_amplitude": 0.007, "dynamic.kinematics.pitch_amplitude": 0.4}
MODELS = {
    "2d": (ROOT / "configs" / "A-4L.yaml", {"mesh": {"fin_size": 1.45e-3, "far_size": 0.3},
                                            "swim": {"cycles": 2, "steps_per_cycle": 64}}, 16, 8),
    "3d": (ROOT / "configs" / "3d" / "A-4L.yaml", {"mesh": {"fin_size": 0.05},
                                                   "swim": {"cycles": 2, "steps_per_cycle": 32}}, 16, 8),
}


@pytest.fixture(scope="module", params=list(MODELS))
def runs(request, tmp_path_factory):
    """The defaults and one run per option changed, of one model."""
    path, over, auto, fewer = MODELS[request.param]
    case = with_values(load_case(path, over), SMALL)
    sys_ = prepare(case, tmp_path_factory.mktemp("m"), water=False).system
    options = {"defaults": {}, "free wake": {"swim.wake": "free"}, "no friction": {"swim.friction": "none"},
               "no suction": {"swim.leading_edge_suction": False}, "fewer panels": {"swim.panels": fewer}}
    out = {name: swim.run(sys_, case=with_values(case, v))[:2] for name, v in options.items()}
    return request.param, case, auto, fewer, out


def test_the_defaults_are_the_documented_ones(runs):
    """panels auto: 16 Glauert terms (2D), 16 rings along the chord (3D) and, on the shipped
    planform, whose span is less than four chords, 16 across; friction ittc-1957:
    C_f = 0.075 / (log10 Re - 2)^2 on both faces of the fin's area, Re on its length."""
    model, case, auto, _, out = runs
    a = out["defaults"][1]
    assert (a["panels"], a["wake"], a["friction_model"], a["leading_edge_suction"]) == (auto, "prescribed", "ittc-1957", True)
    if model == "3d":
        assert (a["spanwise_rings"], a["rings"]) == (16, 256)
    U, rho, nu = case.swim.speed, case.water_density, case.water_viscosity
    length = case.fin.layers[0].length if model == "2d" else case.fin.planform.length
    area = length if model == "2d" else case.fin.planform.area          # 2D: per metre of span
    cf = 0.075 / (math.log10(U * length / nu) - 2) ** 2
    assert a["friction"] == pytest.approx(cf * 0.5 * rho * U ** 2 * 2 * area, rel=1e-12)
    assert a["net_thrust"] == pytest.approx(a["mean_thrust"] - a["friction"], rel=1e-12)


def test_no_friction_leaves_the_water_as_it_was(runs):
    _, _, _, _, out = runs
    a, b = out["defaults"][1], out["no friction"][1]
    assert b["friction"] == 0 and b["net_thrust"] == b["mean_thrust"]
    assert b["mean_thrust"] == a["mean_thrust"] and b["mean_power"] == a["mean_power"]


def test_without_suction_the_thrust_lacks_exactly_the_suction(runs):
    """The suction is a force along the fin's chord: it does not bend the fin, and leaves the fin's
    motion and the water's solution as they were, so the thrust without it is the thrust with
    it less its suction, step by step; and the suction is thrust (positive on the mean). (The
    lift changes too, by the suction's part across the stream on the pitched fin.)"""
    _, _, _, _, out = runs
    (on, a), (off, b) = out["defaults"], out["no suction"]
    h, g = on["histories"], off["histories"]
    assert a["mean_suction"] > 0 and not b["leading_edge_suction"]
    scale = np.abs(h["thrust"]).max()
    assert np.abs(g["thrust"] - (h["thrust"] - h["suction"])).max() < 1e-9 * scale
    tip = np.abs(h["tip_displacement"]).max()
    assert tip > 0 and np.abs(g["tip_displacement"] - h["tip_displacement"]).max() < 1e-12 * tip


def test_a_free_wake_is_the_prescribed_one_at_a_small_kick(runs):
    """At a hundredth of the seed kick the wake's own velocity moves it by a hundredth of the
    prescribed wake's excursion: lift, thrust and power within 1e-3 of the prescribed wake's."""
    _, _, _, _, out = runs
    (pre, a), (free, b) = out["defaults"], out["free wake"]
    h, g = pre["histories"], free["histories"]
    assert b["wake"] == "free"
    assert np.abs(g["lift"] - h["lift"]).max() < 1e-3 * np.abs(h["lift"]).max()
    for k in ("mean_thrust", "mean_power"):
        assert b[k] == pytest.approx(a[k], rel=1e-3), k


def test_a_whole_number_of_panels_is_that_many(runs):
    """Half the default panels: that many in the result, and the mean thrust near the default's:
    within 2e-3 for the sheet, whose terms converge fast (measured: 6.5e-4), within 5 % for the
    lattice, whose error falls as about n^-1.5, so that the change from 8 to 16 rings is some
    twice the error at 16 (measured: 1.0 %, and 2.9 % from 4 to 8)."""
    model, _, _, fewer, out = runs
    a, b = out["defaults"][1], out["fewer panels"][1]
    assert b["panels"] == fewer
    assert b["mean_thrust"] == pytest.approx(a["mean_thrust"], rel=2e-3 if model == "2d" else 0.05)
    assert b["mean_thrust"] != a["mean_thrust"]
