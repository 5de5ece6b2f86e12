# The option table and the configuration builder (firmware/common/fw_setup.c).
$(BIN)/test_fw_setup: $(OBJ)/tests/unit/test_fw_setup.o $(FW_INIT_OBJS) $(LIB_FW_CORE)
	@mkdir -p $(dir $@)
	$(CXX) $^ $(GTEST_LIBS) -lm -o $@

TEST_BINS += $(BIN)/test_fw_setup
