# Unit tests of rcs-sim's port to the firmware (host/sim/port.hpp,
# lcm_port.cpp): which commands count as bad, which state low bits name.
TEST_SIM_PORT := $(BIN)/test_sim_port

$(OBJ)/tests/unit/test_sim_port.o: tests/unit/test_sim_port.cpp | $(LCM_GEN_STAMP)
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) $(HOST_LCM_CXXFLAGS) $(HOST_INC) -Ihost/sim -c $< -o $@

$(TEST_SIM_PORT): $(OBJ)/tests/unit/test_sim_port.o $(OBJ)/host/sim/lcm_port.o $(UDPM_RX_OBJ)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(LCM_LIBS) -lgtest_main -lgtest -pthread -o $@

TEST_BINS += $(TEST_SIM_PORT)
