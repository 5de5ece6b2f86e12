# Tests: gtest unit binaries (each folder's tests/unit/*.mk adds to TEST_BINS),
# pytest integration tests run by tests/run_tests.py.
GTEST_LIBS := -lgtest -lgtest_main -pthread

# Test objects carry line tables only (-g1: file and line in a backtrace or an
# ASan report): full -g debug info of Eigen-heavy test code is about a third of
# their compile time. And -O1: the code under test is the libraries' (-O2), and
# the test bodies compile 28 % faster than at -O2 (test_host_serial.cpp 31.6 ->
# 22.7 s; -O0 is no faster). TEST_DEBUG=-g TEST_OPT=-O0 for a debugger session.
TEST_DEBUG ?= -g1
TEST_OPT   ?= -O1
$(OBJ)/tests/unit/%.o: CXXFLAGS := $(filter-out -g -O2,$(CXXFLAGS)) $(TEST_OPT) $(TEST_DEBUG)

-include $(wildcard tests/unit/*.mk)

.PHONY: tests
tests: $(TEST_BINS)
