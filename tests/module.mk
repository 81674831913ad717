# The test bed's own programs (tests/hil/bed_*.c), independent of drivers/ so
# the bed is proven before anything is built on it.
HIL_BED_BINS := $(BIN)/hil/bed_can $(BIN)/hil/bed_lcm
HIL_TESTS += $(HIL_BED_BINS)

$(BIN)/hil/bed_can: $(OBJ)/tests/hil/bed_can.c.o
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) $^ -o $@

$(OBJ)/tests/hil/bed_lcm.c.o: CFLAGS += $(call pkgcflags,lcm)
$(BIN)/hil/bed_lcm: $(OBJ)/tests/hil/bed_lcm.c.o
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) $^ -o $@ $(call pkglibs,lcm)
