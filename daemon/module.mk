# daemon/: configuration, RT loop, health, LCM publisher, commands, sd_notify.
# libcontactd_daemon.a holds everything except main.c so the tests link it.

DAEMON_SRCS   := $(filter-out daemon/main.c daemon/bench_%.c,$(sort $(wildcard daemon/*.c)))
# C++ only where the standard library does what C's cannot (numfmt.cpp: std::to_chars).
DAEMON_CXX_SRCS := $(sort $(wildcard daemon/*.cpp))
DAEMON_OBJS   := $(patsubst %.c,$(OBJ)/%.c.o,$(DAEMON_SRCS)) $(patsubst %.cpp,$(OBJ)/%.cpp.o,$(DAEMON_CXX_SRCS))
DAEMON_CFLAGS := $(call pkgcflags,lcm yaml-0.1 libsystemd libsodium) -DCONTACTD_PREFIX='"$(PREFIX)"'
# The libraries a program on the daemon's library links, and what it needs after them.
DAEMON_LIBS   := $(LIB)/libcontactd_daemon.a $(LIB)/libcontactd_drivers.a \
                 $(LIB)/libcontactd_core.a $(LIB)/libcontactd_lcm.a
DAEMON_LDLIBS := $(CORE_LDLIBS) $(call pkglibs,lcm yaml-0.1 libsystemd libsodium)

$(OBJ)/daemon/%.c.o: CFLAGS += $(DAEMON_CFLAGS)
$(LIB)/libcontactd_daemon.a: $(DAEMON_OBJS)
ALL_OBJS += $(DAEMON_OBJS)

PROGRAMS += $(BIN)/contactd
$(BIN)/contactd: $(OBJ)/daemon/main.c.o $(DAEMON_LIBS)
LINK_contactd := $(DAEMON_LDLIBS)
BINS += $(BIN)/contactd
INSTALL_BINS += $(BIN)/contactd
DEMO_BINS += $(BIN)/contactd

# Benchmarks: loop wake-up latency at 8 kHz, compute per tick, replay throughput.
PROGRAMS += $(BIN)/bench_daemon
$(BIN)/bench_daemon: $(OBJ)/daemon/bench_daemon.c.o $(OBJ)/tests/unit/daemon/synth.c.o $(DAEMON_LIBS)
LINK_bench_daemon := $(DAEMON_LDLIBS)
BENCHES += $(BIN)/bench_daemon daemon/bench_e2e.sh
# The end-to-end script runs these (no recipe: only their build is asked for).
daemon/bench_e2e.sh: $(BIN)/contactd $(BIN)/contactd-sim $(BIN)/contactd-replay $(BIN)/bench_daemon

# Unit tests (tests/unit/daemon/test_*.c, the Makefile's unit_runner).
$(eval $(call unit_runner,daemon))
$(OBJ)/tests/unit/daemon/%.c.o: CFLAGS += $(DAEMON_CFLAGS)
$(BIN)/test_daemon: $(DAEMON_LIBS)
LINK_test_daemon += $(DAEMON_LDLIBS)
# The runner executes contactd (replay, unprivileged) and contactd-sim (scenarios).
$(BIN)/test_daemon: | $(BIN)/contactd $(BIN)/contactd-sim

# HIL helpers (tests/hil/daemon_*.c), built for the vcan bed.
DAEMON_HIL_SRCS := $(sort $(wildcard tests/hil/daemon_*.c))
DAEMON_HIL_BINS := $(patsubst tests/hil/%.c,$(BIN)/hil/%,$(DAEMON_HIL_SRCS))
$(OBJ)/tests/hil/daemon_%.c.o: CFLAGS += $(DAEMON_CFLAGS)
PROGRAMS += $(DAEMON_HIL_BINS)
$(foreach b,$(DAEMON_HIL_BINS),$(eval $(b): $(OBJ)/tests/hil/$(notdir $(b)).c.o $(DAEMON_LIBS))\
  $(eval LINK_$(notdir $(b)) := $(DAEMON_LDLIBS)))
HIL_TESTS += $(DAEMON_HIL_BINS) $(BIN)/contactd
