# wire/: LCM's UDP multicast wire received by contactd's own code (wire/wire.h;
# Python: wire/lcmwire.py). Its objects go into libcontactd_lcm.a beside the
# checked decoders, which subscribe through it, so every program that
# decodes a contactd message receives it this way.

WIRE_SRCS := wire/url.c wire/reasm.c wire/rx.c
WIRE_OBJS := $(patsubst %.c,$(OBJ)/%.c.o,$(WIRE_SRCS))
$(LIB)/libcontactd_lcm.a: $(WIRE_OBJS)
ALL_OBJS += $(WIRE_OBJS)

# Unit tests (tests/unit/wire/): reassembly against liblcm as the sender, the
# URL; the Python module against the C one on the same datagrams, through
# wire-feed, the reassembler as a filter (tests/common/wire_feed.c).
$(eval $(call unit_runner,wire))
$(BIN)/test_wire: $(LIB)/libcontactd_lcm.a | $(BIN)/wire-feed $(TOOLS_PYTHON)
LINK_test_wire += $(call pkglibs,lcm)
PROGRAMS += $(BIN)/wire-feed
$(BIN)/wire-feed: $(OBJ)/tests/common/wire_feed.c.o $(OBJ)/wire/reasm.c.o
