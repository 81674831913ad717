# The test bed's own programs (tests/hil/bed_*.c), independent of drivers/ so
# the bed is proven before anything is built on it.
HIL_BED_BINS := $(BIN)/hil/bed_can $(BIN)/hil/bed_lcm
HIL_TESTS += $(HIL_BED_BINS)
PROGRAMS  += $(HIL_BED_BINS) $(BIN)/hil/bed_xstate

$(BIN)/hil/bed_can: $(OBJ)/tests/hil/bed_can.c.o

$(OBJ)/tests/hil/bed_lcm.c.o: CFLAGS += $(call pkgcflags,lcm)
$(BIN)/hil/bed_lcm: $(OBJ)/tests/hil/bed_lcm.c.o
LINK_bed_lcm := $(call pkglibs,lcm)

# The user-mode kernel's register-widening shim (preloaded by scripts/can-env.sh
# where the host's XSAVE area is larger than linux.uml's buffer) and the
# register-integrity test that checks the bed with and without it. Both stay
# at baseline x86-64: the test selects its AVX-512 part at run time.
$(LIB)/bed_uml_xstate.so: tests/hil/bed_uml_xstate.c
	@mkdir -p $(@D)
	$(CC) -std=gnu11 -O2 -g $(WARN) -fPIC -shared -o $@ $< -ldl

$(BIN)/hil/bed_xstate: $(OBJ)/tests/hil/bed_xstate.c.o
HIL_TESTS += $(LIB)/bed_uml_xstate.so $(BIN)/hil/bed_xstate
BENCHES += tests/hil/bench_bed.sh
bench: $(LIB)/bed_uml_xstate.so $(BIN)/hil/bed_xstate $(BIN)/bench_daemon
