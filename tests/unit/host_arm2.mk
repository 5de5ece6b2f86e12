# Unit tests of the host 2-link arm model, robot-file parser and integrator.
TEST_HOST_ARM2 := $(BIN)/test_host_arm2

# RCS_SOURCE_DIR lets the test find host/robots/ wherever it is run from.
$(OBJ)/tests/unit/test_host_arm2.o: tests/unit/test_host_arm2.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -Ihost/include -DRCS_SOURCE_DIR='"$(CURDIR)"' -c $< -o $@

# gtest_main before gtest: static libraries resolve left to right.
$(TEST_HOST_ARM2): $(OBJ)/tests/unit/test_host_arm2.o $(LIB)/librcs_host.a
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(HOST_LDLIBS) -lgtest_main -lgtest -pthread -o $@

TEST_BINS += $(TEST_HOST_ARM2)
