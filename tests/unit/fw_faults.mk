# The fault state machine, limits and windows of the firmware core.
$(BIN)/test_fw_faults: $(OBJ)/tests/unit/test_fw_faults.o $(FW_INIT_OBJS) $(LIB_FW_CORE)
	@mkdir -p $(dir $@)
	$(CXX) $^ $(GTEST_LIBS) -lm -o $@

TEST_BINS += $(BIN)/test_fw_faults
