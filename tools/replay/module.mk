# contactd-replay: puts a candump log on SocketCAN buses at its recorded
# spacing (the demo's live part, the HIL tests, a bench's playback).
PROGRAMS += $(BIN)/contactd-replay
$(BIN)/contactd-replay: $(OBJ)/tools/replay/contactd_replay.c.o $(LIB)/libcontactd_drivers.a
BINS         += $(BIN)/contactd-replay
INSTALL_BINS += $(BIN)/contactd-replay
DEMO_BINS    += $(BIN)/contactd-replay
HIL_TESTS    += $(BIN)/contactd-replay

# Its pacing benchmark (a script: needs the simulator for a log).
BENCHES += tools/replay/bench_replay.sh
bench: $(BIN)/contactd-sim $(BIN)/contactd-replay
