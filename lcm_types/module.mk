# LCM message types: every lcm_types/<name>.lcm declares `package contactd;`
# and one struct <name>. lcm-gen writes C (compiled into libcontactd_lcm.a),
# Python (build/gen/python/contactd/) and Java (build/lcm_types.jar, for lcm-spy).
# lcm_check_gen.py writes the field tables that lcm_check.c validates every
# received datagram against before lcm-gen's decoder sees it (lcm_check.h).

LCM_DEFS   := $(sort $(wildcard lcm_types/*.lcm))
LCM_NAMES  := $(basename $(notdir $(LCM_DEFS)))
LCM_GEN_C  := $(GEN)/lcmtypes
LCM_C_SRCS := $(patsubst %,$(LCM_GEN_C)/contactd_%.c,$(LCM_NAMES)) $(LCM_GEN_C)/contactd_checked.c
LCM_C_OBJS := $(patsubst $(GEN)/%.c,$(OBJ)/gen/%.c.o,$(LCM_C_SRCS))
LCM_STAMP  := $(GEN)/.lcm-stamp
LCM_JAR    := $(BUILD)/lcm_types.jar
LCM_CLASSPATH := /usr/share/java/lcm.jar

$(LCM_STAMP): $(LCM_DEFS) lcm_types/lcm_check_gen.py
	@mkdir -p $(LCM_GEN_C) $(GEN)/python $(GEN)/java
	lcm-gen -c --c-cpath $(LCM_GEN_C) --c-hpath $(LCM_GEN_C) --cinclude lcmtypes $(LCM_DEFS)
	$${PYTHON:-python3} lcm_types/lcm_check_gen.py $(LCM_GEN_C) $(LCM_DEFS)
	lcm-gen -p --ppath $(GEN)/python $(LCM_DEFS)
	lcm-gen -j --jpath $(GEN)/java $(LCM_DEFS)
	@touch $@

$(LCM_C_SRCS): $(LCM_STAMP) ;

# Generated code is not ours to keep warning-free.
$(OBJ)/gen/%.c.o: $(GEN)/%.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) -std=gnu11 $(OPT) -w -c $< -o $@

$(LIB)/libcontactd_lcm.a: $(LCM_C_OBJS) $(OBJ)/lcm_types/lcm_check.c.o
ALL_OBJS += $(OBJ)/lcm_types/lcm_check.c.o

# Everything that includes a generated header waits for lcm-gen.
LCM_HEADERS_READY := $(LCM_STAMP)

$(LCM_JAR): $(LCM_STAMP)
	@mkdir -p $(BUILD)/java-classes
	javac -nowarn -d $(BUILD)/java-classes -cp $(LCM_CLASSPATH) $$(find $(GEN)/java -name '*.java')
	jar cf $@ -C $(BUILD)/java-classes .

.PHONY: lcm-types
lcm-types: $(LIB)/libcontactd_lcm.a
ifneq ($(LCM_DEFS),)
BINS += $(LIB)/libcontactd_lcm.a $(LCM_JAR)
endif
