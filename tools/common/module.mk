# What contactd's Python tools share (tools/common/contactd_tools): the
# LCM log index they load through ctypes (lcmlog_index.c: a 30 s log's
# 260 000 events walked in milliseconds, every length checked).
$(LIB)/libcontactd_lcmlog.so: tools/common/lcmlog_index.c tools/common/module.mk
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) -std=gnu11 $(OPT) $(WARN) -fPIC -shared -o $@ $<

BINS += $(LIB)/libcontactd_lcmlog.so
