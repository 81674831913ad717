# core/: robot model, O(n̄) dynamics, observers (C++17 + Eigen behind a C API).
# Every core/*.cpp joins libcontactd_core.a (the localization files too).

CORE_SRCS    := $(sort $(wildcard core/*.cpp))
CORE_OBJS    := $(patsubst %.cpp,$(OBJ)/%.cpp.o,$(CORE_SRCS))
CORE_CFLAGS  := $(call pkgcflags,eigen3 tinyxml2 assimp ccd yaml-0.1) -DEIGEN_RUNTIME_NO_MALLOC
# What a program linking libcontactd_core.a needs after it.
CORE_LDLIBS  := $(call pkglibs,tinyxml2 assimp ccd yaml-0.1) -lstdc++ -lm

$(OBJ)/core/%.cpp.o: CXXFLAGS += $(CORE_CFLAGS)
# The step's hot path: -O3 lets GCC inline the fixed-size Eigen kernels.
$(OBJ)/core/dynamics.cpp.o $(OBJ)/core/observer.cpp.o: CXXFLAGS += -O3
$(LIB)/libcontactd_core.a: $(CORE_OBJS)
ALL_OBJS += $(CORE_OBJS)

# contactd-model: inspection tool.
$(OBJ)/core/tools/contactd_model.cpp.o: CXXFLAGS += $(CORE_CFLAGS)
PROGRAMS += $(BIN)/contactd-model
$(BIN)/contactd-model: $(OBJ)/core/tools/contactd_model.cpp.o $(LIB)/libcontactd_core.a
LINK_contactd-model := $(CORE_LDLIBS)
BINS += $(BIN)/contactd-model
INSTALL_BINS += $(BIN)/contactd-model

# Unit tests (tests/unit/core/test_*.cpp, the Makefile's unit_runner). The
# tests' naive reference model reads the URDF with urdfdom, a reader
# independent of the core's.
$(eval $(call unit_runner,core))
$(OBJ)/tests/unit/core/%.cpp.o: CXXFLAGS += $(CORE_CFLAGS) $(call pkgcflags,urdfdom)
$(BIN)/test_core: $(LIB)/libcontactd_core.a
LINK_test_core += $(CORE_LDLIBS) $(call pkglibs,urdfdom)
# test_pinocchio and test_localize run contactd-model; test_published runs contactd --check.
$(BIN)/test_core: | $(BIN)/contactd-model $(BIN)/contactd

# Benchmark: observer step vs the dense route.
$(OBJ)/bench/core/%.cpp.o: CXXFLAGS += $(CORE_CFLAGS)
PROGRAMS += $(BIN)/bench_core
$(BIN)/bench_core: $(OBJ)/bench/core/bench_core.cpp.o $(LIB)/libcontactd_core.a
LINK_bench_core := $(CORE_LDLIBS)
BENCHES += $(BIN)/bench_core

# Benchmark against Pinocchio (PyPI `pin`, a cmeel prefix of C++ headers and
# libraries inside Python's site-packages; scripts/install-deps.sh installs it).
# Pinocchio is linked by its path, not with -L: the prefix also holds its own
# tinyxml2 and assimp, of other versions than the system's the core is built
# against, which -L would put in their place (the benchmark then crashed).
PIN_PREFIX   := $(shell python3 -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])' 2>/dev/null)/cmeel.prefix
PIN_CXXFLAGS := -isystem $(PIN_PREFIX)/include -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION \
                -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
                -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12
$(OBJ)/bench/core/bench_pinocchio.cpp.o: CXXFLAGS += $(PIN_CXXFLAGS)
PROGRAMS += $(BIN)/bench_pinocchio
$(BIN)/bench_pinocchio: $(OBJ)/bench/core/bench_pinocchio.cpp.o $(LIB)/libcontactd_core.a
LINK_bench_pinocchio := $(PIN_PREFIX)/lib/libpinocchio_default.so -Wl,-rpath,$(PIN_PREFIX)/lib $(CORE_LDLIBS)
BENCHES += $(BIN)/bench_pinocchio

# Benchmark: contact localization per shape, per contact and per tick.
PROGRAMS += $(BIN)/bench_localize
$(BIN)/bench_localize: $(OBJ)/bench/core/bench_localize.cpp.o $(LIB)/libcontactd_core.a
LINK_bench_localize := $(CORE_LDLIBS)
BENCHES += $(BIN)/bench_localize

# Published descriptions (PyPI example-robot-data): how many load, and why
# not (a script: needs contactd-model).
BENCHES += tests/published/bench_published.sh
bench: $(BIN)/contactd-model
