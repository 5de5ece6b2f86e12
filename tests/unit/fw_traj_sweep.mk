# The constant-velocity sweep trajectory (fw_traj, kind sweep) and its file loader.
$(BIN)/test_fw_traj_sweep: $(OBJ)/tests/unit/test_fw_traj_sweep.o $(OBJ)/firmware/app/excitation_load.o \
                           $(FW_INIT_OBJS) $(LIB_FW_CORE)
	@mkdir -p $(dir $@)
	$(CXX) $^ $(GTEST_LIBS) -lm -o $@

TEST_BINS += $(BIN)/test_fw_traj_sweep
