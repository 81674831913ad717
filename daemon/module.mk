# daemon/: configuration, RT loop, health, LCM publisher, commands, sd_notify.
# libcontactd_daemon.a holds everything except main.c so the tests link it.

DAEMON_SRCS   := $(filter-out daemon/main.c daemon/bench_%.c,$(sort $(wildcard daemon/*.c)))
# C++ only where the standard library does what C's cannot (numfmt.cpp: std::to_chars).
DAEMON_CXX_SRCS := $(sort $(wildcard daemon/*.cpp))
DAEMON_OBJS   := $(patsubst %.c,$(OBJ)/%.c.o,$(DAEMON_SRCS)) $(patsubst %.cpp,$(OBJ)/%.cpp.o,$(DAEMON_CXX_SRCS))
DAEMON_CFLAGS := $(call pkgcflags,lcm yaml-0.1 libsystemd libsodium)
# A program linking libcontactd_daemon.a links these after it (core is C++).
DAEMON_LDLIBS := $(LIB)/libcontactd_daemon.a $(LIB)/libcontactd_drivers.a \
                 $(LIB)/libcontactd_core.a $(LIB)/libcontactd_lcm.a \
                 $(CORE_LDLIBS) $(call pkglibs,lcm yaml-0.1 libsystemd libsodium)
DAEMON_LIBS   := $(LIB)/libcontactd_daemon.a $(LIB)/libcontactd_drivers.a \
                 $(LIB)/libcontactd_core.a $(LIB)/libcontactd_lcm.a

$(OBJ)/daemon/%.c.o: CFLAGS += $(DAEMON_CFLAGS)
$(DAEMON_OBJS) $(OBJ)/daemon/main.c.o: | $(LCM_STAMP)
$(LIB)/libcontactd_daemon.a: $(DAEMON_OBJS)
ALL_OBJS += $(DAEMON_OBJS)

# The prefix is compiled into main.c (the default configuration's path). The
# stamp's content is PREFIX and it is rewritten only when PREFIX changes, so
# `make install PREFIX=/usr` after a plain `make` rebuilds contactd for /usr
# instead of installing one that looks in /usr/local.
PREFIX_STAMP := $(BUILD)/prefix
$(PREFIX_STAMP): FORCE
	@mkdir -p $(@D)
	@[ "$$(cat $@ 2>/dev/null)" = '$(PREFIX)' ] || echo '$(PREFIX)' > $@
.PHONY: FORCE
FORCE:
$(OBJ)/daemon/main.c.o: CFLAGS += -DCONTACTD_PREFIX='"$(PREFIX)"'
$(OBJ)/daemon/main.c.o: $(PREFIX_STAMP)

$(BIN)/contactd: $(OBJ)/daemon/main.c.o $(DAEMON_LIBS)
	@mkdir -p $(@D)
	$(CXX) $(LDFLAGS) -o $@ $(OBJ)/daemon/main.c.o $(DAEMON_LDLIBS) $(LDLIBS)
BINS += $(BIN)/contactd
INSTALL_BINS += $(BIN)/contactd

# Benchmarks: loop wake-up latency at 8 kHz, compute per tick, replay throughput.
$(BIN)/bench_daemon: $(OBJ)/daemon/bench_daemon.c.o $(OBJ)/tests/unit/daemon/synth.c.o $(DAEMON_LIBS)
	@mkdir -p $(@D)
	$(CXX) $(LDFLAGS) -o $@ $(OBJ)/daemon/bench_daemon.c.o $(OBJ)/tests/unit/daemon/synth.c.o \
	    $(DAEMON_LDLIBS) $(LDLIBS)
$(OBJ)/daemon/bench_daemon.c.o: | $(LCM_STAMP)
BENCHES += $(BIN)/bench_daemon daemon/bench_e2e.sh
# The end-to-end script runs these (no recipe: only their build is asked for).
daemon/bench_e2e.sh: $(BIN)/contactd $(BIN)/contactd-sim $(BIN)/contactd-replay $(BIN)/bench_daemon

# Unit tests: one Check runner from tests/unit/daemon/*.c.
DAEMON_TEST_SRCS := $(sort $(wildcard tests/unit/daemon/*.c))
DAEMON_TEST_OBJS := $(patsubst %.c,$(OBJ)/%.c.o,$(DAEMON_TEST_SRCS))
$(OBJ)/tests/unit/daemon/%.c.o: CFLAGS += $(DAEMON_CFLAGS) $(call pkgcflags,check)
$(DAEMON_TEST_OBJS): | $(LCM_STAMP)
# The runner executes contactd (replay, unprivileged) and contactd-sim (scenarios).
$(BIN)/test_daemon: $(DAEMON_TEST_OBJS) $(DAEMON_LIBS) $(BIN)/contactd $(BIN)/contactd-sim
	@mkdir -p $(@D)
	$(CXX) $(LDFLAGS) -o $@ $(DAEMON_TEST_OBJS) $(DAEMON_LDLIBS) $(call pkglibs,check) $(LDLIBS)
ifneq ($(DAEMON_TEST_SRCS),)
UNIT_RUNNERS += $(BIN)/test_daemon
endif

# HIL helpers (tests/hil/daemon_*.c), built for the vcan bed.
DAEMON_HIL_SRCS := $(sort $(wildcard tests/hil/daemon_*.c))
DAEMON_HIL_BINS := $(patsubst tests/hil/%.c,$(BIN)/hil/%,$(DAEMON_HIL_SRCS))
$(OBJ)/tests/hil/daemon_%.c.o: CFLAGS += $(DAEMON_CFLAGS)
$(patsubst %.c,$(OBJ)/%.c.o,$(DAEMON_HIL_SRCS)): | $(LCM_STAMP)
$(BIN)/hil/daemon_%: $(OBJ)/tests/hil/daemon_%.c.o $(DAEMON_LIBS)
	@mkdir -p $(@D)
	$(CXX) $(LDFLAGS) -o $@ $< $(DAEMON_LDLIBS) $(LDLIBS)
HIL_TESTS += $(DAEMON_HIL_BINS) $(BIN)/contactd
