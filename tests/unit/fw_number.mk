# The number parser as the MCU image builds it (no strtod).
$(OBJ)/tests/unit/fw_number_nostrtod.o: firmware/common/fw_number.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -DFW_NO_STRTOD $(FW_INC) -c $< -o $@

$(BIN)/test_fw_number: $(OBJ)/tests/unit/test_fw_number.o $(OBJ)/tests/unit/fw_number_nostrtod.o
	@mkdir -p $(dir $@)
	$(CXX) $^ $(GTEST_LIBS) -lm -o $@

TEST_BINS += $(BIN)/test_fw_number
