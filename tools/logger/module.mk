# contactd-logger: every message on the group into an LCM event log, received
# through contactd's own receiver (wire/wire.h) instead of liblcm's.

$(OBJ)/tools/logger/logger.c.o: CFLAGS += $(call pkgcflags,lcm yaml-0.1)
PROGRAMS += $(BIN)/contactd-logger
$(BIN)/contactd-logger: $(OBJ)/tools/logger/logger.c.o $(OBJ)/tools/monitor/lcmconf.c.o $(LIB)/libcontactd_lcm.a
LINK_contactd-logger := $(call pkglibs,lcm yaml-0.1)

BINS         += $(BIN)/contactd-logger
INSTALL_BINS += $(BIN)/contactd-logger
DEMO_BINS    += $(BIN)/contactd-logger
HIL_TESTS    += $(BIN)/contactd-logger
