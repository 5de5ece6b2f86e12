# Tests: gtest unit binaries (each folder's tests/unit/*.mk adds to TEST_BINS),
# pytest integration tests run by tests/run_tests.py.
GTEST_LIBS := -lgtest -lgtest_main -pthread

# Test objects carry line tables only (-g1: file and line in a backtrace or an
# ASan report): full -g debug info of Eigen-heavy test code is about a third of
# their compile time. TEST_DEBUG=-g for a debugger session.
TEST_DEBUG ?= -g1
$(OBJ)/tests/unit/%.o: CXXFLAGS := $(filter-out -g,$(CXXFLAGS)) $(TEST_DEBUG)

-include $(wildcard tests/unit/*.mk)

.PHONY: tests
tests: $(TEST_BINS)
