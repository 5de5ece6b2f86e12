# Unit tests of the udpm receiver of rcs-logger, rcs-fw and rcs-sim
# (lcmtypes/udpm_rx.c) against
# liblcm's own publisher on a private port.
TEST_LOGGER := $(BIN)/test_logger

$(OBJ)/tests/unit/test_logger.o: tests/unit/test_logger.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) $(LCM_CFLAGS) -c $< -o $@

$(TEST_LOGGER): $(OBJ)/tests/unit/test_logger.o $(UDPM_RX_OBJ)
	@mkdir -p $(dir $@)
	$(CXX) $(LDFLAGS) $^ $(LCM_LIBS) -lgtest_main -lgtest -pthread -o $@

TEST_BINS += $(TEST_LOGGER)
