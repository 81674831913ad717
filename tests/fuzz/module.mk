# libFuzzer targets, one per input contactd reads: the DBC parser, a frame
# through the decoder and the devices, candump lines and logs (--replay), the
# daemon's configuration reader, the core's configuration and URDF loader, and
# the checked decode of every LCM type. `make fuzz` builds and runs them, `make
# unit` smoke-runs them on their corpora (tests/fuzz/corpus/<target>/); a plain
# `make` does not build them.
#
# Built with clang: every source is compiled once into build/fuzz-obj/ with
# coverage, ASan and UBSan instrumentation, and shared by the targets using it.
FUZZ_CC  ?= clang
FUZZ_CXX ?= clang++
FUZZ_OBJ := $(BUILD)/fuzz-obj
FUZZ_SAN := -fsanitize=address,undefined -fno-sanitize-recover=undefined
FUZZ_CPPFLAGS := -g -O1 -fsanitize=fuzzer-no-link $(FUZZ_SAN) -D_GNU_SOURCE -I. -I$(GEN) $(DEPFLAGS)

$(FUZZ_OBJ)/%.c.o: %.c | $(LCM_STAMP)
	@mkdir -p $(@D)
	$(FUZZ_CC) -std=gnu11 $(FUZZ_CPPFLAGS) $(FUZZ_FLAGS) -c $< -o $@
$(FUZZ_OBJ)/%.cpp.o: %.cpp | $(LCM_STAMP)
	@mkdir -p $(@D)
	$(FUZZ_CXX) -std=c++17 $(FUZZ_CPPFLAGS) -DEIGEN_MPL2_ONLY $(CORE_CFLAGS) $(FUZZ_FLAGS) -c $< -o $@
# lcm-gen's C, not ours to keep warning-free.
$(FUZZ_OBJ)/gen/%.c.o: $(GEN)/%.c | $(LCM_STAMP)
	@mkdir -p $(@D)
	$(FUZZ_CC) -std=gnu11 $(FUZZ_CPPFLAGS) $(FUZZ_FLAGS) -w -c $< -o $@
# One decode target per LCM type: the same source with the type's name.
$(FUZZ_OBJ)/tests/fuzz/fuzz_lcm_%.c.o: tests/fuzz/fuzz_lcm.c | $(LCM_STAMP)
	@mkdir -p $(@D)
	$(FUZZ_CC) -std=gnu11 $(FUZZ_CPPFLAGS) $(FUZZ_FLAGS) -DLCM_TYPE=contactd_$* -c $< -o $@

fuzz_objs = $(patsubst %,$(FUZZ_OBJ)/%.o,$(1))
$(FUZZ_OBJ)/daemon/%.c.o: FUZZ_FLAGS += $(call pkgcflags,yaml-0.1)
# LCM 1.3.1's inline decoders memcpy zero bytes to the NULL that lcm_malloc(0)
# returns for an empty array: undefined in the letter of C, harmless in glibc,
# and not ours to change; that one check is off so the fuzzers reach the rest.
FUZZ_LCM_OBJS := $(call fuzz_objs,lcm_types/lcm_check.c) $(patsubst $(GEN)/%.c,$(FUZZ_OBJ)/gen/%.c.o,$(LCM_C_SRCS)) \
                 $(call fuzz_objs,wire/url.c wire/reasm.c wire/rx.c)
FUZZ_LCM_FLAGS := -fno-sanitize=nonnull-attribute $(call pkgcflags,lcm)
$(FUZZ_LCM_OBJS): FUZZ_FLAGS += $(FUZZ_LCM_FLAGS)
$(FUZZ_OBJ)/tests/fuzz/fuzz_lcm_%.c.o: FUZZ_FLAGS += $(FUZZ_LCM_FLAGS)

FUZZ_DRV := $(BIN)/fuzz_dbc $(BIN)/fuzz_frame $(BIN)/fuzz_candump
$(foreach f,$(FUZZ_DRV),$(eval $(f): $(call fuzz_objs,tests/fuzz/$(notdir $(f)).c $(DRV_SRCS))))
$(BIN)/fuzz_candump_load: $(call fuzz_objs,tests/fuzz/fuzz_candump_load.c drivers/candump.c drivers/can_frame.c)
$(BIN)/fuzz_config: $(call fuzz_objs,tests/fuzz/fuzz_config.c daemon/config.c daemon/yconf.c)
FUZZ_LINK_fuzz_config := $(call pkglibs,yaml-0.1)
FUZZ_CORE := $(BIN)/fuzz_core_config $(BIN)/fuzz_urdf
$(foreach f,$(FUZZ_CORE),$(eval $(f): $(call fuzz_objs,tests/fuzz/$(notdir $(f)).cpp $(CORE_SRCS)))\
  $(eval FUZZ_LINK_$(notdir $(f)) := $(CORE_LDLIBS)))
FUZZ_LCM := $(patsubst %,$(BIN)/fuzz_lcm_%,$(LCM_NAMES))
$(foreach f,$(FUZZ_LCM),$(eval $(f): $(FUZZ_OBJ)/tests/fuzz/$(notdir $(f)).c.o $(FUZZ_LCM_OBJS) $(BUILD)/fuzz/.lcm-seeds)\
  $(eval FUZZ_LINK_$(notdir $(f)) := $(call pkglibs,lcm)))

# The LCM reassembly (wire/reasm.c) on sequences of datagrams.
$(BIN)/fuzz_wire: $(call fuzz_objs,tests/fuzz/fuzz_wire.c wire/reasm.c)

FUZZERS += $(FUZZ_DRV) $(BIN)/fuzz_candump_load $(BIN)/fuzz_config $(FUZZ_CORE) $(FUZZ_LCM) $(BIN)/fuzz_wire
$(FUZZERS):
	@mkdir -p $(@D)
	$(FUZZ_CXX) -fsanitize=fuzzer $(FUZZ_SAN) -o $@ $(filter %.o,$^) $(FUZZ_LINK_$(@F)) -lm

# Seeds for this build's LCM fingerprints (committed ones go stale when a type changes).
$(BUILD)/fuzz/.lcm-seeds: $(LCM_STAMP) tests/fuzz/lcm_corpus.py
	@mkdir -p $(@D)
	PYTHONPATH=$(GEN)/python $${PYTHON:-python3} tests/fuzz/lcm_corpus.py $(BUILD)/fuzz
	@touch $@
