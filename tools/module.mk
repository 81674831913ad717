# Tools for the people who use contactd: the live monitor, the example
# supervisor, the signing command client, lcm-spy, the demo. See docs/.

TOOLS_LCMCONF_OBJS := $(OBJ)/tools/monitor/lcmconf.c.o $(OBJ)/tools/monitor/view.c.o
TOOLS_ALL_OBJS     := $(TOOLS_LCMCONF_OBJS) $(OBJ)/tools/monitor/monitor.c.o \
                      $(OBJ)/tools/examples/policy.c.o $(OBJ)/tools/examples/supervisor.c.o \
                      $(OBJ)/tools/examples/command.c.o $(OBJ)/tests/unit/tools/test_tools.c.o
TOOLS_LDLIBS       := $(call pkglibs,lcm yaml-0.1)
$(TOOLS_ALL_OBJS): CFLAGS += $(call pkgcflags,lcm yaml-0.1)

PROGRAMS += $(BIN)/contactd-monitor $(BIN)/contactd-supervisor-example $(BIN)/contactd-command
$(BIN)/contactd-monitor: $(OBJ)/tools/monitor/monitor.c.o $(TOOLS_LCMCONF_OBJS) $(LIB)/libcontactd_lcm.a
LINK_contactd-monitor := $(TOOLS_LDLIBS)

# The supervisor signs its payload commands with the daemon's own mac (daemon/cmdauth.c).
$(OBJ)/tools/examples/supervisor.c.o $(OBJ)/tools/examples/command.c.o: CFLAGS += $(call pkgcflags,libsodium)
$(BIN)/contactd-supervisor-example: $(OBJ)/tools/examples/policy.c.o $(OBJ)/tools/examples/supervisor.c.o \
                                    $(OBJ)/daemon/cmdauth.c.o $(TOOLS_LCMCONF_OBJS) $(LIB)/libcontactd_lcm.a
LINK_contactd-supervisor-example := $(TOOLS_LDLIBS) $(call pkglibs,libsodium)

# The signing command client: the daemon's own key reading and mac (daemon/cmdauth.c).
$(BIN)/contactd-command: $(OBJ)/tools/examples/command.c.o $(OBJ)/daemon/cmdauth.c.o $(TOOLS_LCMCONF_OBJS) \
                         $(LIB)/libcontactd_lcm.a
LINK_contactd-command := $(TOOLS_LDLIBS) $(call pkglibs,libsodium)

# Unit tests (tests/unit/tools/: test_tools.c, and the scripts of the Python tools).
$(eval $(call unit_runner,tools))
$(BIN)/test_tools: $(OBJ)/tools/examples/policy.c.o $(TOOLS_LCMCONF_OBJS) $(LIB)/libcontactd_lcm.a
LINK_test_tools += $(TOOLS_LDLIBS)

# The Python interpreter that has lcm, numpy and matplotlib (the one
# scripts/install-deps.sh served), pinned at build time: inside the CAN
# environment PATH starts with /usr/bin, whose python3 may be another one.
TOOLS_PYTHON := $(BUILD)/tools/python3
$(TOOLS_PYTHON):
	@mkdir -p $(@D)
	ln -sfn "$$($${PYTHON:-python3} -c 'import sys; print(sys.executable)')" $@

BINS         += $(BIN)/contactd-monitor $(BIN)/contactd-supervisor-example $(BIN)/contactd-command $(TOOLS_PYTHON)
INSTALL_BINS += $(BIN)/contactd-monitor $(BIN)/contactd-command
# The demo's summary and plots read the LCM log with the generated Python types.
DEMO_BINS    += $(BIN)/contactd-monitor $(TOOLS_PYTHON) $(LCM_STAMP)
HIL_TESTS    += $(BIN)/contactd-monitor $(BIN)/contactd-supervisor-example $(BIN)/contactd-command $(TOOLS_PYTHON) $(LCM_JAR)

# lcm-spy with a class path that works on Java 17 (the packaged wrapper passes
# -Xincgc, which Java 17 refuses). SPY_ARGS, e.g. SPY_ARGS=--lcm-url=udpm://...
SPY_CLASSPATH := $(LCM_JAR):/usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar
.PHONY: spy
spy: $(LCM_JAR)
	java -cp $(SPY_CLASSPATH) lcm.spy.Spy $(SPY_ARGS)

# The class path, for tests/hil/test_tools_spy.sh (prints nothing else).
.PHONY: spy-classpath
spy-classpath: $(LCM_JAR)
	@echo $(SPY_CLASSPATH)

# The crafted-log cases the log-reading tools must pass (also a unit runner:
# tests/unit/tools/test_crafted_logs.sh).
.PHONY: check-crafted-logs
check-crafted-logs: $(TOOLS_PYTHON) $(BIN)/contactd-export $(LIB)/libcontactd_lcmlog.so
	tests/unit/tools/test_crafted_logs.sh
