# drivers: SocketCAN buses, DBC codec, devices, bus load (C11), contactd-dbc,
# the layer's Check runner, HIL helper and benchmark. Its fuzzers are in
# tests/fuzz/module.mk.
DRV_SRCS := drivers/can_frame.c drivers/candump.c drivers/can_bus.c drivers/dbc.c drivers/dbc_codec.c \
            drivers/devices.c drivers/busload.c
DRV_OBJS := $(patsubst %.c,$(OBJ)/%.c.o,$(DRV_SRCS))

$(LIB)/libcontactd_drivers.a: $(DRV_OBJS)
ALL_OBJS += $(DRV_OBJS)

PROGRAMS += $(BIN)/contactd-dbc
$(BIN)/contactd-dbc: $(OBJ)/drivers/contactd_dbc.c.o $(LIB)/libcontactd_drivers.a
BINS         += $(LIB)/libcontactd_drivers.a $(BIN)/contactd-dbc
INSTALL_BINS += $(BIN)/contactd-dbc

# The rig's device set, shared by the runner, the HIL helper and the benchmark.
DRV_RIG_OBJ := $(OBJ)/tests/common/rig_devset.c.o

# Unit tests (tests/unit/drivers/test_*.c, the Makefile's unit_runner). The
# runner also calls the cantools oracle (contactd-dbc) and the fuzzers' smoke
# runs (`make unit` builds them).
$(eval $(call unit_runner,drivers))
$(BIN)/test_drivers: $(DRV_RIG_OBJ) $(LIB)/libcontactd_drivers.a | $(BIN)/contactd-dbc

# HIL helper (runs inside the CAN-capable kernel).
PROGRAMS += $(BIN)/hil/drivers_hil
$(BIN)/hil/drivers_hil: $(OBJ)/tests/hil/drivers_hil.c.o $(DRV_RIG_OBJ) $(LIB)/libcontactd_drivers.a
HIL_TESTS += $(BIN)/hil/drivers_hil $(BIN)/contactd-dbc

# Benchmark.
PROGRAMS += $(BIN)/bench_drivers
$(BIN)/bench_drivers: $(OBJ)/drivers/bench_drivers.c.o $(DRV_RIG_OBJ) $(LIB)/libcontactd_drivers.a
BENCHES += $(BIN)/bench_drivers
PROGRAMS += $(BIN)/bench_devices
$(BIN)/bench_devices: $(OBJ)/drivers/bench_devices.c.o $(LIB)/libcontactd_drivers.a
BENCHES += $(BIN)/bench_devices
