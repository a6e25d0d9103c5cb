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


def interruptible_child() -> None:
    """A child process's SIGINT back at its default before it starts (Popen's preexec_fn), so
    that its Python raises KeyboardInterrupt: a shell that runs the suite in the background
    starts it with SIGINT ignored, the children inherit that, and Python then installs no
    handler of its own (the Ctrl-C tests would see a command run on)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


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

