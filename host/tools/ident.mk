# Parameter identification logs: the firmware plays the Fourier
# excitations of host/robots/*.exc against the simulator with friction,
# encoder quantization and measurement noise on, lcm-logger records
# (host/tools/scenario.py: record_ident_logs). Then rcs-ident, when built.
IDENT_OUT := $(OUT)/ident

.PHONY: ident-record
ident-record: $(BIN)/rcs-fw $(BIN)/rcs-sim
	$(PY) -c 'import sys; sys.path.insert(0, "host/tools"); import scenario; \
	  sys.exit(scenario.record_ident_logs("$(IDENT_OUT)", build="$(BUILD)"))'
	@if [ -x $(BIN)/rcs-ident ]; then echo "ident-record: $(BIN)/rcs-ident is built: identify from $(IDENT_OUT)/manifest.json"; \
	 else echo "ident-record: no $(BIN)/rcs-ident in this build: logs recorded only"; fi
