# wire/: LCM's UDP multicast wire received by contactd's own code (wire/wire.h;
# Python: wire/lcmwire.py). Its objects go into libcontactd_lcm.a beside the
# checked decoders, which subscribe through it, so every program that
# decodes a contactd message receives it this way.

WIRE_SRCS := wire/url.c wire/reasm.c wire/rx.c
WIRE_OBJS := $(patsubst %.c,$(OBJ)/%.c.o,$(WIRE_SRCS))
# Output signatures (wire/sign.h): a program that signs or verifies links
# libsodium too; the others never pull this member from the archive.
WIRE_SIGN_OBJS := $(OBJ)/wire/sign.c.o
$(WIRE_SIGN_OBJS): CFLAGS += $(call pkgcflags,libsodium)
$(LIB)/libcontactd_lcm.a: $(WIRE_OBJS) $(WIRE_SIGN_OBJS)
ALL_OBJS += $(WIRE_OBJS) $(WIRE_SIGN_OBJS)

# Unit tests (Check): reassembly against liblcm as the sender, the socket
# filter, the URL; the Python module against the C one on the same datagrams.
WIRE_TEST_OBJS := $(OBJ)/tests/unit/wire/test_wire.c.o
$(WIRE_TEST_OBJS): CFLAGS += $(call pkgcflags,lcm check libsodium)
$(WIRE_TEST_OBJS): | $(LCM_STAMP)
$(BIN)/test_wire: $(WIRE_TEST_OBJS) $(LIB)/libcontactd_lcm.a $(BIN)/wire-feed $(BIN)/fuzz_wire | $(TOOLS_PYTHON)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $(WIRE_TEST_OBJS) $(LIB)/libcontactd_lcm.a $(call pkglibs,lcm check libsodium) $(LDLIBS)
UNIT_RUNNERS += $(BIN)/test_wire

# The reassembler as a filter, for the C/Python comparison: datagrams in,
# one line per message and the counters out (tests/unit/wire/wire_feed.c).
$(BIN)/wire-feed: $(OBJ)/tests/unit/wire/wire_feed.c.o $(OBJ)/wire/reasm.c.o
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ $(LDLIBS)

# libFuzzer: datagram sequences, raw and derived from valid fragmentations
# (tests/fuzz/fuzz_wire.c).
WIRE_FUZZ_FLAGS := -std=gnu11 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
                   -D_GNU_SOURCE -I.
$(BIN)/fuzz_wire: tests/fuzz/fuzz_wire.c wire/reasm.c wire/wire.h
	@mkdir -p $(@D)
	$(or $(FUZZ_CC),clang) $(WIRE_FUZZ_FLAGS) -o $@ tests/fuzz/fuzz_wire.c wire/reasm.c
FUZZERS += $(BIN)/fuzz_wire
BINS    += $(BIN)/fuzz_wire $(BIN)/wire-feed

# make bench: the cost of signed outputs per message (wire/bench_sign.c).
$(OBJ)/wire/bench_sign.c.o: CFLAGS += $(call pkgcflags,libsodium)
$(BIN)/bench_sign: $(OBJ)/wire/bench_sign.c.o $(LIB)/libcontactd_lcm.a
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $< $(LIB)/libcontactd_lcm.a $(call pkglibs,libsodium) $(LDLIBS)
BENCHES += $(BIN)/bench_sign
