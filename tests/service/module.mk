# tests/service/: contactd's unit and package under a real systemd (the
# user-mode kernel booted on a clean Debian root, tests/service/run.sh).
# The one program of its own: the thread staller for the watchdog check.

PROGRAMS += $(BIN)/service/stall-thread
$(BIN)/service/stall-thread: $(OBJ)/tests/service/stall_thread.c.o
SERVICE_TESTS += $(BIN)/service/stall-thread
ALL_OBJS += $(OBJ)/tests/service/stall_thread.c.o
