# acsflow: `make demo` runs the main job, `make test` the tests. Each creates .venv when missing.
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
STAMP   = $(VENV)/.installed-stamp
OUT    ?= out

.PHONY: demo test bench results models envelope atdnn-envelope envelope-campaign lint clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	# Exactly torch==2.13.0 first: it is the CPU build on these machines (platform.md).
	$(BIN)/pip install --quiet torch==2.13.0
	$(BIN)/pip install --quiet -e '.[dev,dask]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/acsflow demo --out $(OUT)/demo

# The tests on TEST_WORKERS processes (pytest-xdist; `auto`: one per core), a file per worker
# at a time (module fixtures are built once); TEST_WORKERS=0 runs them in this process.
TEST_WORKERS ?= auto
test: $(STAMP)
	$(BIN)/pytest -n $(TEST_WORKERS) --dist loadfile --no-loadscope-reorder

bench: $(STAMP)
	$(BIN)/pip install -q -e '.[bench]'
	$(BIN)/python benchmarks/run.py --out docs/performance.md

# The committed ATDNN observers (models/README.md): the 'referenced' input (command minus
# the friction trim at the measured wheel speed), Adam, 2 restarts, on the thesis's data set
# (diagrams/training.yaml, simulated once into the data cache). About 30 s per axis on 2 cores.
# Then the threshold curves the diagrams load (diagrams/fdi/detectors/): the ATDNN's, the
# linear wheel model's and the baseline's (models/AXIS[_linear|_baseline]_thresholds.npz).
models: $(STAMP)
	for axis in roll pitch yaw; do \
	  $(BIN)/acsflow fdi train --axis $$axis --data thesis --input referenced --restarts 2 \
	    --iters 1500 --seed 0 --quiet --out models/$$axis.npz || exit 1; \
	  $(BIN)/python -c "from acsflow.fdi.observers.model import load_model as m; \
	    print(m('models/$$axis.npz').describe())" > models/$$axis.txt || exit 1; \
	  $(BIN)/acsflow fdi thresholds --axis $$axis --quiet --out models/ || exit 1; \
	  mv models/thresholds_$${axis}_recall.npz models/$${axis}_thresholds.npz || exit 1; \
	  for rival in linear baseline; do \
	    $(BIN)/acsflow fdi thresholds --axis $$axis --model $$rival --quiet --out models/ || exit 1; \
	    mv models/thresholds_$${axis}_recall.npz models/$${axis}_$${rival}_thresholds.npz || exit 1; \
	  done; \
	done

# docs/results.md and docs/results/: every study of the FDI issue with the committed
# observers, side by side with ../shared/reference/thesis_tables (simulations cached in
# the data cache; the GRU rivals are trained first, into $(OUT)/models as $ACSFLOW_GRU_DIR).
# Needs the thesis's tables in ../shared/reference/thesis_tables (or $ACSFLOW_THESIS_TABLES).
# Deterministic: a clean clone regenerates the committed files (checked: a clone beside
# shared/, 15 min).
results: $(STAMP)
	for axis in roll pitch yaw; do \
	  ACSFLOW_GRU_DIR=$(OUT)/models $(BIN)/acsflow fdi train-gru --axis $$axis || exit 1; \
	done
	ACSFLOW_GRU_DIR=$(OUT)/models $(BIN)/python -m acsflow.results_doc

# The physics detector across the operating envelope (fdi/scenarios/envelope.yaml, docs/envelope.md):
# design runs (seed 1) -> models/physics.npz, physics_thresholds.npz,
# physics_cusum_thresholds.npz; then every detector x decision scored on unseen fault-free
# envelope runs (seeds 2 and 4, 2400 axis-hours) and on fault runs. About 10 min on 2 cores.
envelope: $(STAMP)
	$(BIN)/acsflow fdi physics-design
	$(BIN)/acsflow fdi envelope-detectors --seeds 2,4

# The ATDNN trained over the operating envelope (docs/envelope.md section 8, detector
# atdnn_envelope): the thesis's 6x3x1 network on the envelope_sampled data set (fdi/scenarios/
# envelope.yaml's sampler, seeds 5-6: loads, slews both ways, speeds of either sign, 0-40 degC;
# simulated once into the data cache), symmetric scaling, Adam with the healthy wheel's steady law in
# the loss, seed 0 -> models/AXIS_envelope.npz; then its curves from the envelope design runs (seed 1)
# -> models/AXIS_envelope_thresholds.npz. About 7 min per axis on 2 shared cores.
atdnn-envelope: $(STAMP)
	for axis in roll pitch yaw; do \
	  $(BIN)/acsflow fdi train --axis $$axis --data envelope_sampled --input referenced \
	    --scaling symmetric --restarts 1 --iters 1000 --seed 0 --steady-weight 1e4 --quiet \
	    --out models/$${axis}_envelope.npz || exit 1; \
	  $(BIN)/python -c "from acsflow.fdi.observers.model import load_model as m; \
	    print(m('models/$${axis}_envelope.npz').describe())" > models/$${axis}_envelope.txt || exit 1; \
	done
	$(BIN)/acsflow fdi atdnn-envelope

# The three-axis campaign over the envelope (docs/envelope.md section 6): 100 scenarios of
# 3000 min, every detector x rule of fdi/studies/campaign_diagram.CHAINS in one diagram
# beside one plant, batches of 10 cached in $$ACSFLOW_DATA/envelope_campaign (resumes).
# Roughly 1 h of CPU; CAMPAIGN_N / CAMPAIGN_SEED choose the size and draw.
CAMPAIGN_N ?= 100
CAMPAIGN_SEED ?= 1
envelope-campaign: $(STAMP)
	$(BIN)/acsflow fdi campaign --envelope --n $(CAMPAIGN_N) --seed $(CAMPAIGN_SEED) --batch 10 \
	    --png docs/envelope_campaign.png

lint: $(STAMP)
	$(BIN)/ruff check blocks runtime fdi acsflow tests

clean:
	rm -rf $(OUT) .pytest_cache
