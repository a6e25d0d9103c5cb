"""Shared helpers: small cases written inline, built once per module."""

from __future__ import annotations

import functools
import subprocess
import sys

import numpy as np
import pytest

from fincli.config import parse_case
from fincli.geometry import build_mesh
from fincli.strip.system import assemble

SEED_LENGTHS = [0.8, 0.6, 0.5, 0.4, 0.3]


def fin(*args, cwd=None, timeout=600):
    """The `fin` command as a user runs it, in a process of its own."""
    return subprocess.run([sys.executable, "-m", "fincli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout)


def modal_then_dynamic(config, out, options, duration=0.5):
    """`fin modal` then a short `fin dynamic` of a config into one file, both with `options`;
    checks that both succeed and print their summaries, returns the dynamic run's result."""
    r = fin("modal", config, "-o", out, *options)
    assert r.returncode == 0, r.stderr
    assert "wet/dry ratio of f1" in r.stdout
    r = fin("dynamic", config, "-o", out, "--duration", duration, *options)
    assert r.returncode == 0, r.stderr
    assert "solver: reduced" in r.stdout
    return r


def case_text(layers, extra: str = "") -> str:
    """YAML for a case with plies [(length, angle), ...] and extra top-level YAML."""
    lines = ["fin:", "  layers:"]
    lines += [f"    - {{length: {l}, angle: {a}}}" for l, a in layers]
    return "\n".join(lines) + "\n" + extra


def make_case(layers, extra: str = "", name: str = "case"):
    return parse_case(case_text(layers, f"name: {name}\n" + extra), source=f"<{name}>")


@functools.lru_cache(maxsize=None)
def built(layers: tuple, extra: str = "", water: bool = True, stiffness_factor: float = 1.0):
    """(case, system) for a case, cached across the test session."""
    case = make_case(layers, extra)
    return case, assemble(case, build_mesh(case), water=water, stiffness_factor=stiffness_factor)


def seed_layers(n: int, first: int):
    return tuple((SEED_LENGTHS[i], first if i % 2 == 0 else 90 - first) for i in range(n))


def beam_frequencies(E_eff, h, length, rho, n=4):
    """Euler-Bernoulli cantilever: f_n = b_n^2 / (2 pi l^2) sqrt(E h^2 / (12 rho))."""
    b = np.array([1.8751041, 4.6940911, 7.8547574, 10.9955407])[:n]
    return b ** 2 / (2 * np.pi * length ** 2) * np.sqrt(E_eff * h ** 2 / (12 * rho))


@pytest.fixture
def tmp_cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.fixture(scope="session")
def disk_added_mass(tmp_path_factory):
    """The rigid 0.1 m disk's added mass [kg] in the 3D pool (`plate.reference.disk_case` with
    the given mesh keys, incompressible water), each mesh solved once a session: the pool's own
    test and the lattice's check against it share the fine one."""
    from fincli.plate import reference as pref
    from fincli.runs import prepare

    @functools.lru_cache(maxsize=None)
    def mass(**kw):
        where = tmp_path_factory.mktemp("disk")
        return pref.rigid_added_mass(prepare(pref.disk_case(**kw), where).system)
    return mass


# The suite's longest tests (`--durations` in CI's log, 2026-12-22), started first: the two
# workers then share the rest as they free up, instead of one of them ending the run alone on a
# long test collected late (longest-first scheduling). A test missing from the list runs where
# it was collected; a name that no longer exists is ignored.
FIRST = (
    "test_swim3d.py::test_the_report_swims_2d_and_3d_side_by_side_with_a_map",
    "test_study.py::test_interrupted_sweep_resumes_with_only_the_rest",
    "test_study.py::test_grid_on_a_local_cluster_equals_single_runs",
    "test_swim.py::test_convergence_in_steps_and_panels",
    "test_study.py::test_a_real_scheduler_survives_a_killed_worker",
    "test_fit.py::test_noisy_synthetic_recovery_and_the_standard_errors",
    "test_pool3d.py::test_3d_report_sets_2d_and_3d_side_by_side",
    "test_tls.py::test_sweep_through_a_tls_scheduler_matches_the_local_cluster",
    "test_study.py::test_optimize_finds_a_known_optimum",
    "test_mesh_check.py::test_mesh_check_changes_shrink_as_the_mesh_is_refined",
    "test_swim.py::test_the_elastic_energy_of_a_cycle_balances",
    "test_swim3d.py::test_the_free_wake_settles_in_steps_and_in_its_core",
    "test_study.py::test_swim_sweep_against_single_runs",
    "test_swim.py::test_sudden_start_against_wagner_and_the_steady_slope",
    "test_large.py::test_plate_under_a_dead_tip_force_against_the_elastica",
)


def pytest_collection_modifyitems(config, items):
    def rank(item):
        name = f"{item.path.name}::{item.originalname}"
        return FIRST.index(name) if name in FIRST else len(FIRST)

    items.sort(key=rank)                     # stable: the rest keep their order
