# Host side (C++17 + Eigen): librcs_host.a (robot-file parser, 2-link arm
# model) and the plant simulator rcs-sim (talks LCM).
HOST_LIB      := $(LIB)/librcs_host.a
HOST_LIB_OBJS := $(patsubst host/src/%.cpp,$(OBJ)/host/src/%.o,$(wildcard host/src/*.cpp))
HOST_SIM      := $(BIN)/rcs-sim
HOST_SIM_OBJS := $(patsubst host/sim/%.cpp,$(OBJ)/host/sim/%.o,$(wildcard host/sim/*.cpp))
HOST_INC      := -Ihost/include

# -fPIC: the rcs Python extension (host/python) links this same library
# rather than compiling host/src a second time (this file is a prerequisite:
# objects of an older build without the flag are rebuilt).
# HOST_OPT: the plants' dynamics (and rcs-sim's and rcs-batch's objects) at
# -O3, measured in rcs-batch --profile: the Puma's plant step 16.8 -> 12.5 us
# a tick, the tendon robot's 88 -> 68 us,
# with every per-tick message of both logs the same byte for byte as at -O2
# (no -ffast-math or -march: the same floating-point operations in the same order).
HOST_OPT ?= -O3
$(OBJ)/host/src/%.o: host/src/%.cpp host/rules.mk
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) $(HOST_OPT) -fPIC $(HOST_INC) -c $< -o $@

# Includes generated LCM headers: they must exist before the first compile
# (order-only); later changes are tracked by the -MMD dependency files.
# -fno-strict-aliasing: LCM 1.3's lcm_coretypes.h (de)codes double arrays
# through int64_t pointers; the header-only C++ types inline that and g++ -O2
# then reads back 0.0 for every double (checked at start-up by rcs-sim).
HOST_LCM_CXXFLAGS := -I$(GEN)/cpp -Ilcmtypes -fno-strict-aliasing

$(OBJ)/host/sim/%.o: host/sim/%.cpp host/rules.mk | $(LCM_GEN_STAMP)
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) $(HOST_OPT) $(HOST_LCM_CXXFLAGS) $(HOST_INC) -c $< -o $@

$(HOST_LIB): $(HOST_LIB_OBJS)
	@mkdir -p $(dir $@)
	@rm -f $@
	ar rcs $@ $^

$(HOST_SIM): $(HOST_SIM_OBJS) $(HOST_LIB) $(UDPM_RX_OBJ)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(LCM_LIBS) $(HOST_LDLIBS) -o $@

ALL_TARGETS += $(HOST_LIB) $(HOST_SIM)

# rcs-robot: the serial-link library (kinematics, dynamics, trajectories) from
# the shell, JSON out. RCS_SOURCE_DIR lets it find host/robots/ by robot name.
HOST_ROBOT := $(BIN)/rcs-robot

$(OBJ)/host/cli/%.o: host/cli/%.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) $(HOST_INC) -DRCS_SOURCE_DIR='"$(CURDIR)"' -c $< -o $@

$(HOST_ROBOT): $(OBJ)/host/cli/robot_main.o $(HOST_LIB)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(HOST_LDLIBS) -o $@

ALL_TARGETS += $(HOST_ROBOT)

# rcs-tendon: the X-joint tendon robot of the tendon paper (statics, the
# open-loop step, the pulley-radius fit, the zeros analysis of eqs. 10-11).
HOST_TENDON := $(BIN)/rcs-tendon

$(HOST_TENDON): $(OBJ)/host/cli/tendon_main.o $(HOST_LIB)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(HOST_LDLIBS) -o $@

ALL_TARGETS += $(HOST_TENDON)

# rcs-logger: lcm-logger's file format without its 30-message queue (see
# host/logger/main.c); the runs and tests record with it.
HOST_LOGGER := $(BIN)/rcs-logger

$(OBJ)/host/logger/%.o: host/logger/%.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(LCM_CFLAGS) -c $< -o $@

$(HOST_LOGGER): $(OBJ)/host/logger/main.o $(UDPM_RX_OBJ)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $^ $(LCM_LIBS) -o $@

ALL_TARGETS += $(HOST_LOGGER)

# rcs-run: one scenario file (host/scenarios) run end to end, logged and
# analysed (host/tools/rcs_run.py); a launcher that names this checkout and build.
HOST_RUN := $(BIN)/rcs-run

$(HOST_RUN): host/rules.mk
	@mkdir -p $(dir $@)
	@printf '#!/bin/sh\nexec %s %s --build %s "$$@"\n' '$(PY)' '$(abspath host/tools/rcs_run.py)' '$(abspath $(BUILD))' > $@
	@chmod +x $@

ALL_TARGETS += $(HOST_RUN)

# rcs-campaign: a campaign spec (host/scenarios/campaigns) run case by case on
# Dask (host/tools/rcs_campaign.py, docs/campaign.md) by the venv's Python,
# which has distributed (host/python/requirements.txt, `make py`).
HOST_CAMPAIGN := $(BIN)/rcs-campaign

$(HOST_CAMPAIGN): host/rules.mk
	@mkdir -p $(dir $@)
	@printf '#!/bin/sh\n[ -x %s ] || { echo "rcs-campaign: %s is missing: run make py" >&2; exit 2; }\nexec %s %s --build %s "$$@"\n' \
	  '$(abspath $(PY_VPY))' '$(abspath $(PY_VPY))' '$(abspath $(PY_VPY))' '$(abspath host/tools/rcs_campaign.py)' '$(abspath $(BUILD))' > $@
	@chmod +x $@

ALL_TARGETS += $(HOST_CAMPAIGN)
