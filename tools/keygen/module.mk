# contactd-keygen: the key pair of contactd's signed outputs (wire/sign.h).

$(OBJ)/tools/keygen/keygen.c.o: CFLAGS += $(call pkgcflags,libsodium)
$(BIN)/contactd-keygen: $(OBJ)/tools/keygen/keygen.c.o
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ $(call pkglibs,libsodium) $(LDLIBS)

BINS         += $(BIN)/contactd-keygen
INSTALL_BINS += $(BIN)/contactd-keygen
HIL_TESTS    += $(BIN)/contactd-keygen
