# Unit tests of rcs-logger's udpm receiver (host/logger/udpm_rx.c) against
# liblcm's own publisher on a private port.
TEST_LOGGER := $(BIN)/test_logger

$(OBJ)/tests/unit/test_logger.o: tests/unit/test_logger.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) $(LCM_CFLAGS) -Ihost/logger -c $< -o $@

$(TEST_LOGGER): $(OBJ)/tests/unit/test_logger.o $(OBJ)/host/logger/udpm_rx.o
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(LCM_LIBS) -lgtest_main -lgtest -pthread -o $@

TEST_BINS += $(TEST_LOGGER)
