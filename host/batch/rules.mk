# rcs-batch: the firmware's tick and the simulator's plant tick in one
# process (host/batch/main.cpp): rcs-fw's app objects but its main and
# --help, rcs-sim's objects but its main.
HOST_BATCH      := $(BIN)/rcs-batch
HOST_BATCH_OBJS := $(patsubst host/batch/%.cpp,$(OBJ)/host/batch/%.o,$(wildcard host/batch/*.cpp))
BATCH_FW_OBJS   := $(filter-out $(OBJ)/firmware/app/main.o $(OBJ)/firmware/app/usage.o,$(FW_APP_OBJS)) $(FW_COMMON_OBJS)
BATCH_SIM_OBJS  := $(filter-out $(OBJ)/host/sim/main.o,$(HOST_SIM_OBJS))

$(OBJ)/host/batch/%.o: host/batch/%.cpp host/rules.mk | $(LCM_GEN_STAMP)
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) $(HOST_OPT) $(HOST_LCM_CXXFLAGS) $(HOST_INC) -Ihost/sim $(FW_INC) -I$(GEN)/c $(LCM_CFLAGS) -c $< -o $@

$(HOST_BATCH): $(HOST_BATCH_OBJS) $(BATCH_SIM_OBJS) $(BATCH_FW_OBJS) $(HOST_LIB) $(LIB_FW_CORE) $(LIB_LCMTYPES)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(LCM_LIBS) $(HOST_LDLIBS) -o $@

ALL_TARGETS += $(HOST_BATCH)

# make run's scenarios over LCM and in batch, their logs compared
# (host/tools/batch_compare.py, docs/batch.md).
.PHONY: batch-compare
batch-compare: deps
	@$(MAKE) --no-print-directory all
	$(PY) host/tools/batch_compare.py $(RUN_SCENARIOS)

# The plant's integrator: make run's scenarios in batch with RK4 and Tsit5 at
# several step counts against a fine reference (host/tools/integrator_study.py,
# docs/integrator.md).
.PHONY: integrator-study
integrator-study: deps
	@$(MAKE) --no-print-directory all
	$(PY) host/tools/integrator_study.py $(RUN_SCENARIOS)
