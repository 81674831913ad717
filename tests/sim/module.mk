# Simulator, scenario generator, frame replayer, and the paper reproduction.
SIM_CXX_SRCS := tests/sim/model.cpp tests/sim/yamltree.cpp tests/sim/sim.cpp tests/sim/sim_io.cpp
SIM_OBJS     := $(patsubst %.cpp,$(OBJ)/%.cpp.o,$(SIM_CXX_SRCS))
SIM_PKGS     := eigen3 urdfdom yaml-0.1

$(OBJ)/tests/sim/%.cpp.o: CXXFLAGS += $(call pkgcflags,$(SIM_PKGS) check)

$(LIB)/libcontactd_sim.a: $(SIM_OBJS)

SIM_LDLIBS := $(call pkglibs,urdfdom yaml-0.1)

$(BIN)/test_sim: $(OBJ)/tests/sim/test_sim.cpp.o $(LIB)/libcontactd_sim.a
	@mkdir -p $(@D)
	$(CXX) $(LDFLAGS) -o $@ $^ $(SIM_LDLIBS) $(call pkglibs,check) $(LDLIBS)

UNIT_RUNNERS += $(BIN)/test_sim
