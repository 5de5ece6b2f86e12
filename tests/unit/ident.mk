# Unit tests of the identification tool (identification/): the log reader, the
# regressors against rcs::rne / the arm2 model, base parameters, the fits on
# synthetic logs with known truth (arm2, Puma 560, tendon robot), excitation,
# and the rcs-ident CLI's errors (run with popen: an order-only prerequisite).
TEST_IDENT      := $(BIN)/test_ident
TEST_IDENT_SRCS := $(wildcard tests/unit/test_ident_*.cpp)
TEST_IDENT_OBJS := $(patsubst tests/unit/%.cpp,$(OBJ)/tests/unit/%.o,$(TEST_IDENT_SRCS))

$(TEST_IDENT_OBJS): $(OBJ)/tests/unit/%.o: tests/unit/%.cpp | $(LCM_GEN_STAMP)
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) $(IDENT_CXXFLAGS) -DRCS_SOURCE_DIR='"$(CURDIR)"' -DRCS_BIN_DIR='"$(abspath $(BIN))"' -c $< -o $@

$(TEST_IDENT): $(TEST_IDENT_OBJS) $(IDENT_LIB) $(HOST_LIB) | $(IDENT_BIN)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(CERES_LIBS) $(HOST_LDLIBS) -lgtest_main -lgtest -pthread -o $@

TEST_BINS += $(TEST_IDENT)
