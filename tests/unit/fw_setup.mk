# The option table and the configuration builder (firmware/common/fw_setup.c).
# (its --help check runs rcs-fw)
$(OBJ)/tests/unit/test_fw_setup.o: CXXFLAGS += -DRCS_BIN_DIR='"$(abspath $(BIN))"'
$(BIN)/test_fw_setup: $(OBJ)/tests/unit/test_fw_setup.o $(FW_INIT_OBJS) $(LIB_FW_CORE) | $(BIN)/rcs-fw
	@mkdir -p $(dir $@)
	$(CXX) $^ $(GTEST_LIBS) -lm -o $@

TEST_BINS += $(BIN)/test_fw_setup
