# Unit tests of the plant's fixed-step rules (host/include/rcs/integrator.hpp).
TEST_INTEGRATOR := $(BIN)/test_integrator

$(OBJ)/tests/unit/test_integrator.o: tests/unit/test_integrator.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -Ihost/include -c $< -o $@

$(TEST_INTEGRATOR): $(OBJ)/tests/unit/test_integrator.o
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ -lgtest_main -lgtest -pthread -o $@

TEST_BINS += $(TEST_INTEGRATOR)
