# fincli: set-up, tests, the seed study and benchmarks. Every target makes its own .venv.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
CASES  := A-2L A-3L A-4L A-5L B-2L B-3L B-4L B-5L
SRC    := $(wildcard fincli/*.py fincli/fem/*.py fincli/flow/*.py fincli/meshing/*.py fincli/strip/*.py)
STAMP  := $(VENV)/.installed
REPORT := $(wildcard fincli/report/*.py)

.PHONY: setup test study study-3d design results bench clean
.DELETE_ON_ERROR:

# Two jobs at a time, one a core, unless the command line sets the jobs (make -j1: one at a time).
ifeq ($(filter -j%,$(MAKEFLAGS)),)
MAKEFLAGS += -j2
endif

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

setup: $(STAMP)

## The test suite (unit, physics and the shipped configs' smoke runs), over the cores with
## pytest-xdist, one BLAS and one numba thread a worker (the workers fill the cores: the 3D tests
## ran 10 % longer with the compiled sums on two threads in each), the 15 slowest tests listed
## at the end.
TEST_JOBS ?= 2
test: $(STAMP)
	OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 NUMBA_NUM_THREADS=1 $(BIN)/python -m pytest -q -n $(TEST_JOBS) --dist loadgroup --durations=15

## The seed study: every case's modal and dynamic analysis in the pool and its swim in a
## stream (with the linear structure and with large deflection), each fin's cruising speed with the
## shipped swimmer at the seed kick and over the kick frequency, A-5L's swim with a free wake, the swim
## studies of one layup of each family over the kick frequency, then the report.
study: report/README.md

results: $(CASES:%=results/%.h5) $(CASES:%=results/large/%.h5) $(CASES:%=results/cruise/%.h5) results/free/A-5L.h5

SWIM_STUDIES := studies/A-5L-swim studies/B-5L-swim
CRUISE_STUDIES := $(CASES:%=studies/%-cruise)

# A case is rerun when its config, the base config or the code changed.
results/%.h5: configs/%.yaml configs/base.yaml $(SRC) | $(STAMP)
	$(BIN)/fin modal $< -o $@
	$(BIN)/fin dynamic $< -o $@
	$(BIN)/fin swim $< -o $@

# The swim with large displacements and rotations (fin.deflection: large), beside the linear one.
results/large/%.h5: configs/%.yaml configs/base.yaml $(SRC) | $(STAMP)
	$(BIN)/fin swim $< --deflection large -o $@

# One layup's swim with a free wake (swim.wake: free), beside the prescribed one: the roll-up.
results/free/%.h5: configs/%.yaml configs/base.yaml $(SRC) | $(STAMP)
	$(BIN)/fin swim $< --wake free -o $@

# The swimmer of configs/swimmer.yaml propelled by each fin: its cruising speed (fin swim --self-propelled).
results/cruise/%.h5: configs/%.yaml configs/base.yaml configs/swimmer.yaml $(SRC) | $(STAMP)
	$(BIN)/fin swim $< --self-propelled -o $@

studies/%-swim/designs.csv: configs/studies/%-swim.yaml configs/%.yaml configs/base.yaml $(SRC) | $(STAMP)
	rm -rf studies/$*-swim
	$(BIN)/fin sweep $< -o studies/$*-swim

# Each fin's cruise over the kick frequency: the report's speed against frequency with the
# iso-power curves, and the layups ranked at one ankle power.
studies/%-cruise/designs.csv: configs/studies/%-cruise.yaml configs/%.yaml configs/base.yaml configs/swimmer.yaml $(SRC) | $(STAMP)
	rm -rf studies/$*-cruise
	$(BIN)/fin sweep $< -o studies/$*-cruise

report/README.md: $(CASES:%=results/%.h5) $(CASES:%=results/large/%.h5) $(CASES:%=results/cruise/%.h5) results/free/A-5L.h5 $(SWIM_STUDIES:%=%/designs.csv) $(CRUISE_STUDIES:%=%/designs.csv) $(REPORT) | $(STAMP)
	$(BIN)/fin report $(CASES:%=results/%.h5) $(CASES:%=results/large/%.h5) $(CASES:%=results/cruise/%.h5) results/free/A-5L.h5 $(SWIM_STUDIES) $(CRUISE_STUDIES) -o report

## The seed layups in 3D (configs/3d): wet modes, 10 s dynamics, the swim (small and large deflection)
## and the cruise with the shipped swimmer, A-4L's swim with a free wake, the efficiency map of A-4L over speed and kick frequency,
## then a report beside the 2D ones.
study-3d: report-3d/README.md

SRC3D  := $(SRC) $(wildcard fincli/plate/*.py)
MAP3D  := studies/A-4L-3d-swim-map

results/3d/%-3d.h5: configs/3d/%.yaml configs/3d/base.yaml $(SRC3D) | $(STAMP)
	$(BIN)/fin modal $< -o $@
	$(BIN)/fin dynamic $< -o $@
	$(BIN)/fin swim $< -o $@

# the condensed plate for every layup: the reduced one's passing check (A-4L 0.52 %) still leaves
# its efficiency 1.9 % off the condensed plate's, as much as large deflection moves it
results/3d/large/%-3d.h5: configs/3d/%.yaml configs/3d/base.yaml $(SRC3D) | $(STAMP)
	$(BIN)/fin swim $< --deflection large --structure condensed -o $@

results/3d/free/%-3d.h5: configs/3d/%.yaml configs/3d/base.yaml $(SRC3D) | $(STAMP)
	$(BIN)/fin swim $< --wake free -o $@

results/3d/cruise/%-3d.h5: configs/3d/%.yaml configs/3d/base.yaml configs/swimmer.yaml $(SRC3D) | $(STAMP)
	$(BIN)/fin swim $< --self-propelled -o $@

$(MAP3D)/designs.csv: configs/studies/A-4L-3d-swim-map.yaml configs/3d/A-4L.yaml configs/3d/base.yaml $(SRC3D) | $(STAMP)
	rm -rf $(MAP3D)
	$(BIN)/fin sweep $< -o $(MAP3D)

report-3d/README.md: $(CASES:%=results/%.h5) $(CASES:%=results/3d/%-3d.h5) $(CASES:%=results/3d/large/%-3d.h5) $(CASES:%=results/3d/cruise/%-3d.h5) results/3d/free/A-4L-3d.h5 $(SWIM_STUDIES:%=%/designs.csv) $(MAP3D)/designs.csv $(REPORT) | $(STAMP)
	$(BIN)/fin report $(CASES:%=results/%.h5) $(CASES:%=results/3d/%-3d.h5) $(CASES:%=results/3d/large/%-3d.h5) $(CASES:%=results/3d/cruise/%-3d.h5) results/3d/free/A-4L-3d.h5 $(SWIM_STUDIES) $(MAP3D) -o report-3d

## Planform and layup designed together (configs/studies/3d-design.yaml): fin optimize on the 3D
## swim over the planform's span and taper and the plies' length, angle, rails and presence; the
## Pareto set tabled (studies/3d-design/pareto.csv) and drawn (pareto-fins.png).
design: studies/3d-design/pareto.csv

studies/3d-design/pareto.csv: configs/studies/3d-design.yaml configs/3d/design.yaml configs/3d/base.yaml $(SRC3D) $(wildcard fincli/study/*.py) | $(STAMP)
	rm -rf studies/3d-design
	$(BIN)/fin optimize $< -o studies/3d-design

## Phase timings of the solvers, the reduced dynamic solver against the full one, a fit, a sweep, the 3D plate and pool, the swim.
bench: $(STAMP)
	$(BIN)/python bench/bench.py
	$(BIN)/python bench/reduced.py
	$(BIN)/python bench/fit.py
	$(BIN)/python bench/study.py
	$(BIN)/python bench/plate.py
	$(BIN)/python bench/pool3d.py
	$(BIN)/python bench/swim.py
	$(BIN)/python bench/swim3d.py
	$(BIN)/python bench/wake.py
	$(BIN)/python bench/convergence.py
	$(BIN)/python bench/large.py
	$(BIN)/python bench/design.py

clean:
	rm -rf results report report-3d studies meshes/*.msh meshes/*.key meshes/*.npz
