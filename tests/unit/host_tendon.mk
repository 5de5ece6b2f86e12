# Unit tests of the X-joint tendon robot (host/include/rcs/tendon.hpp): the
# model against independent derivations, the tendon paper's claims (open-loop
# step, signs of B, zeros table) and the rcs-tendon CLI (run with popen: the
# binary is an order-only prerequisite).
TEST_HOST_TENDON      := $(BIN)/test_host_tendon
TEST_HOST_TENDON_SRCS := $(wildcard tests/unit/test_host_tendon*.cpp)
TEST_HOST_TENDON_OBJS := $(patsubst tests/unit/%.cpp,$(OBJ)/tests/unit/%.o,$(TEST_HOST_TENDON_SRCS))

$(TEST_HOST_TENDON_OBJS): $(OBJ)/tests/unit/%.o: tests/unit/%.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -Ihost/include -DRCS_SOURCE_DIR='"$(CURDIR)"' -DRCS_BIN_DIR='"$(abspath $(BIN))"' -c $< -o $@

$(TEST_HOST_TENDON): $(TEST_HOST_TENDON_OBJS) $(LIB)/librcs_host.a | $(BIN)/rcs-tendon
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(HOST_LDLIBS) -lgtest_main -lgtest -pthread -o $@

TEST_BINS += $(TEST_HOST_TENDON)
