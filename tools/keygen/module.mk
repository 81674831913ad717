# contactd-keygen: the key pair of contactd's signed outputs (wire/sign.h).

$(OBJ)/tools/keygen/keygen.c.o: CFLAGS += $(call pkgcflags,libsodium)
PROGRAMS += $(BIN)/contactd-keygen
$(BIN)/contactd-keygen: $(OBJ)/tools/keygen/keygen.c.o
LINK_contactd-keygen := $(call pkglibs,libsodium)

BINS         += $(BIN)/contactd-keygen
INSTALL_BINS += $(BIN)/contactd-keygen
DEMO_BINS    += $(BIN)/contactd-keygen
HIL_TESTS    += $(BIN)/contactd-keygen
