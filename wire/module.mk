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

# Unit tests (tests/unit/wire/): reassembly against liblcm as the sender, the
# URL, the output signatures; the Python module against the C one on the same
# datagrams, through wire-feed, the reassembler as a filter
# (tests/common/wire_feed.c), and on the same signatures.
$(eval $(call unit_runner,wire))
$(OBJ)/tests/unit/wire/test_wire.c.o: CFLAGS += $(call pkgcflags,libsodium)
$(BIN)/test_wire: $(LIB)/libcontactd_lcm.a | $(BIN)/wire-feed $(TOOLS_PYTHON)
LINK_test_wire += $(call pkglibs,lcm libsodium)
PROGRAMS += $(BIN)/wire-feed
$(BIN)/wire-feed: $(OBJ)/tests/common/wire_feed.c.o $(OBJ)/wire/reasm.c.o

# make bench: the cost of signed outputs per message (wire/bench_sign.c).
$(OBJ)/wire/bench_sign.c.o: CFLAGS += $(call pkgcflags,libsodium)
PROGRAMS += $(BIN)/bench_sign
$(BIN)/bench_sign: $(OBJ)/wire/bench_sign.c.o $(LIB)/libcontactd_lcm.a
LINK_bench_sign := $(call pkglibs,libsodium)
BENCHES += $(BIN)/bench_sign

# The index of LCM logs (wire/lcmlog_index.c), the one log reader of the
# Python programs (wire/lcmlog.py loads it through ctypes): a 30 s log's
# 260 000 events walked in milliseconds, every length checked.
$(LIB)/libcontactd_lcmlog.so: wire/lcmlog_index.c wire/module.mk
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) -std=gnu11 $(OPT) $(WARN) -fPIC -shared -o $@ $<

BINS += $(LIB)/libcontactd_lcmlog.so
