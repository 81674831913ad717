# contactd-tune (tools/tune/): detection gains and thresholds from logs of free
# motion (docs/tuning.md). It lives with the tools, not in core/tools, because
# it spans layers: it reads LCM logs (the generated types), runs the core on
# what they carry, and turns candump logs into LCM logs with the daemon's
# replay.

$(OBJ)/tools/tune/%.cpp.o: CXXFLAGS += $(CORE_CFLAGS) $(call pkgcflags,lcm)
PROGRAMS += $(BIN)/contactd-tune
$(BIN)/contactd-tune: $(OBJ)/tools/tune/contactd_tune.cpp.o $(LIB)/libcontactd_core.a $(LIB)/libcontactd_lcm.a
LINK_contactd-tune := $(CORE_LDLIBS) $(call pkglibs,lcm)

BINS         += $(BIN)/contactd-tune
INSTALL_BINS += $(BIN)/contactd-tune

# Its check on simulated logs (tests/unit/tune): needs the simulator, the daemon.
$(eval $(call unit_runner,tune))
$(BIN)/test_tune: | $(BIN)/contactd-tune $(BIN)/contactd-sim $(BIN)/contactd
