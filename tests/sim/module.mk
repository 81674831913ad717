# Simulator (libcontactd_sim.a, contactd-sim), frame replayer (contactd-replay),
# the layer's unit tests (test_sim), and `make paper`.
SIM_CXX_SRCS := tests/sim/model.cpp tests/sim/yamltree.cpp tests/sim/sim.cpp tests/sim/sim_io.cpp \
                tests/sim/can_out.cpp
SIM_OBJS     := $(patsubst %.cpp,$(OBJ)/%.cpp.o,$(SIM_CXX_SRCS))
SIM_PKGS     := eigen3 urdfdom yaml-0.1

$(OBJ)/tests/sim/%.cpp.o: CXXFLAGS += $(call pkgcflags,$(SIM_PKGS) check)

$(LIB)/libcontactd_sim.a: $(SIM_OBJS)

SIM_LDLIBS := $(LIB)/libcontactd_sim.a $(LIB)/libcontactd_drivers.a $(call pkglibs,urdfdom yaml-0.1)

$(BIN)/contactd-sim: $(OBJ)/tests/sim/main_sim.cpp.o $(LIB)/libcontactd_sim.a $(LIB)/libcontactd_drivers.a
	@mkdir -p $(@D)
	$(CXX) $(LDFLAGS) -o $@ $< $(SIM_LDLIBS) $(LDLIBS)

$(BIN)/contactd-replay: $(OBJ)/tests/sim/replay.c.o $(LIB)/libcontactd_drivers.a
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ $(LDLIBS)

$(BIN)/test_sim: $(OBJ)/tests/sim/test_sim.cpp.o $(LIB)/libcontactd_sim.a $(LIB)/libcontactd_drivers.a
	@mkdir -p $(@D)
	$(CXX) $(LDFLAGS) -o $@ $< $(SIM_LDLIBS) $(call pkglibs,check) $(LDLIBS)

BINS         += $(LIB)/libcontactd_sim.a $(BIN)/contactd-sim $(BIN)/contactd-replay
INSTALL_BINS += $(BIN)/contactd-replay
UNIT_RUNNERS += $(BIN)/test_sim
HIL_TESTS    += $(BIN)/contactd-sim $(BIN)/contactd-replay
