# `make soak`: the real-time soak (host/tools/soak.py): the arm2
# PI-sat run over LCM, firmware and simulator on their own 1 kHz clocks, for
# SOAK_SECONDS; the period error and compute time distributions, overruns and
# link quality in $(OUT)/soak/ (soak.txt, soak.json, soak_period_error.png).
SOAK_SECONDS ?= 600
SOAK_ARGS    ?=

soak: deps
	@$(MAKE) --no-print-directory $(BIN)/rcs-fw $(BIN)/rcs-sim
	$(PY) host/tools/soak.py --build $(BUILD) --seconds $(SOAK_SECONDS) --out $(OUT)/soak $(SOAK_ARGS)
