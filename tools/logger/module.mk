# contactd-logger: every message on the group into an LCM event log, received
# through contactd's own receiver (wire/wire.h) instead of liblcm's.

$(OBJ)/tools/logger/logger.c.o: CFLAGS += $(call pkgcflags,lcm yaml-0.1)
$(OBJ)/tools/logger/logger.c.o: | $(LCM_STAMP)
# (Spelled out: tools/module.mk, which names these, is read after this file.)
$(BIN)/contactd-logger: $(OBJ)/tools/logger/logger.c.o $(OBJ)/tools/monitor/lcmconf.c.o $(LIB)/libcontactd_lcm.a
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $(filter %.o,$^) $(LIB)/libcontactd_lcm.a $(call pkglibs,lcm yaml-0.1) $(LDLIBS)

BINS         += $(BIN)/contactd-logger
INSTALL_BINS += $(BIN)/contactd-logger
HIL_TESTS    += $(BIN)/contactd-logger
