# Identification: librcs_ident.a (LCM log reader, regressors, base
# parameters, filtering, the Ceres fit, Fourier excitation, synthetic runs)
# and the tool rcs-ident (identify / excite / synth). C++17, Ceres + Eigen.
IDENT_LIB      := $(LIB)/librcs_ident.a
IDENT_LIB_OBJS := $(patsubst identification/src/%.cpp,$(OBJ)/identification/src/%.o,$(wildcard identification/src/*.cpp))
IDENT_BIN      := $(BIN)/rcs-ident
IDENT_CLI_OBJS := $(patsubst identification/cli/%.cpp,$(OBJ)/identification/cli/%.o,$(wildcard identification/cli/*.cpp))
# -fno-strict-aliasing: the generated LCM C++ headers (see host/rules.mk).
IDENT_CXXFLAGS := -Iidentification/include $(HOST_INC) -I$(GEN)/cpp -fno-strict-aliasing
# Ceres 2.1 of Debian 12 is a shared library that brings its own SuiteSparse,
# LAPACK and BLAS dependencies; glog and gflags are in its public headers.
CERES_LIBS     := -lceres -lglog -lgflags -lpthread

$(OBJ)/identification/%.o: identification/%.cpp | $(LCM_GEN_STAMP)
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) $(IDENT_CXXFLAGS) -DRCS_SOURCE_DIR='"$(CURDIR)"' -c $< -o $@

$(IDENT_LIB): $(IDENT_LIB_OBJS)
	@mkdir -p $(dir $@)
	@rm -f $@
	ar rcs $@ $^

$(IDENT_BIN): $(IDENT_CLI_OBJS) $(IDENT_LIB) $(HOST_LIB)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(CERES_LIBS) $(HOST_LDLIBS) -o $@

ALL_TARGETS += $(IDENT_LIB) $(IDENT_BIN)

# Identification from the CAN bus of a HIL VM run (about 6 min; not in `make test`).
.PHONY: ident-can
ident-can: $(IDENT_BIN) $(BIN)/rcs-fw $(BIN)/rcs-sim $(BIN)/rcs-logger $(BIN)/rcs-run
	RCS_BUILD=$(abspath $(BUILD)) HIL_CACHE=$(abspath $(BUILD))/hil $(PY) -m pytest -q -s -p no:cacheprovider tests/hil/ident_can_check.py
