# Unit tests of the host serial-link library (kinematics, dynamics,
# trajectories, loader), the Robotics Toolbox paper's printed values, and the
# rcs-robot CLI (run with popen: the binary is an order-only prerequisite).
TEST_HOST_SERIAL      := $(BIN)/test_host_serial
TEST_HOST_SERIAL_SRCS := $(wildcard tests/unit/test_host_serial*.cpp)
TEST_HOST_SERIAL_OBJS := $(patsubst tests/unit/%.cpp,$(OBJ)/tests/unit/%.o,$(TEST_HOST_SERIAL_SRCS))

$(TEST_HOST_SERIAL_OBJS): $(OBJ)/tests/unit/%.o: tests/unit/%.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -Ihost/include -DRCS_SOURCE_DIR='"$(CURDIR)"' -DRCS_BIN_DIR='"$(abspath $(BIN))"' -c $< -o $@

$(TEST_HOST_SERIAL): $(TEST_HOST_SERIAL_OBJS) $(LIB)/librcs_host.a | $(BIN)/rcs-robot
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(HOST_LDLIBS) -lgtest_main -lgtest -pthread -o $@

TEST_BINS += $(TEST_HOST_SERIAL)
