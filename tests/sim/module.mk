# Simulator (libcontactd_sim.a, contactd-sim) and `make paper`. Its unit
# tests are tests/unit/sim/.
SIM_CXX_SRCS := tests/sim/model.cpp tests/sim/yamltree.cpp tests/sim/sim.cpp tests/sim/sim_io.cpp \
                tests/sim/can_out.cpp
SIM_OBJS     := $(patsubst %.cpp,$(OBJ)/%.cpp.o,$(SIM_CXX_SRCS))
SIM_PKGS     := eigen3 yaml-0.1

$(OBJ)/tests/sim/%.cpp.o: CXXFLAGS += $(call pkgcflags,$(SIM_PKGS)) $(CORE_CFLAGS)
$(LIB)/libcontactd_sim.a: $(SIM_OBJS)

# The simulator reads the configuration through the core's loader.
SIM_LIBS := $(LIB)/libcontactd_sim.a $(LIB)/libcontactd_drivers.a $(LIB)/libcontactd_core.a

PROGRAMS += $(BIN)/contactd-sim
$(BIN)/contactd-sim: $(OBJ)/tests/sim/main_sim.cpp.o $(SIM_LIBS)
LINK_contactd-sim := $(CORE_LDLIBS)

BINS      += $(LIB)/libcontactd_sim.a $(BIN)/contactd-sim
DEMO_BINS += $(BIN)/contactd-sim
HIL_TESTS += $(BIN)/contactd-sim

# Unit tests (tests/unit/sim/test_*.cpp): masses against the URDF as urdfdom
# (an independent reader) parses it, the two independent dynamics codes
# compared (core linked), contactd-replay's dry run, the cantools check.
$(eval $(call unit_runner,sim))
$(OBJ)/tests/unit/sim/%.cpp.o: CXXFLAGS += $(call pkgcflags,$(SIM_PKGS) urdfdom) $(CORE_CFLAGS)
$(BIN)/test_sim: $(SIM_LIBS) | $(BIN)/contactd-replay
LINK_test_sim += $(CORE_LDLIBS) $(call pkglibs,urdfdom)

# ---- make paper -------------------------------------------------------------
# GCC 12 reports a false maybe-uninitialized inside Eigen's eigen-solver.
$(OBJ)/tests/paper/%.cpp.o: CXXFLAGS += $(call pkgcflags,$(SIM_PKGS)) -Wno-maybe-uninitialized
PROGRAMS += $(BIN)/paper_fig4
$(BIN)/paper_fig4: $(OBJ)/tests/paper/fig4.cpp.o $(SIM_LIBS)
LINK_paper_fig4 := $(CORE_LDLIBS)
PROGRAMS += $(BIN)/paper_multi
$(BIN)/paper_multi: $(OBJ)/tests/paper/multi.cpp.o $(SIM_LIBS)
LINK_paper_multi := $(CORE_LDLIBS)
PROGRAMS += $(BIN)/paper_detect
# --daemon: through contactd's own loop (tests/paper/daemon_path.c), the daemon's library.
$(OBJ)/tests/paper/daemon_path.c.o: CFLAGS += $(DAEMON_CFLAGS)
$(BIN)/paper_detect: $(OBJ)/tests/paper/detect.cpp.o $(OBJ)/tests/paper/daemon_path.c.o $(SIM_LIBS) $(DAEMON_LIBS)
LINK_paper_detect := $(DAEMON_LDLIBS)
$(OBJ)/tests/paper/detect.cpp.o $(OBJ)/tests/paper/multi.cpp.o: CXXFLAGS += $(CORE_CFLAGS)
PROGRAMS += $(BIN)/paper_identify
$(BIN)/paper_identify: $(OBJ)/tests/paper/identify.cpp.o $(SIM_LIBS)
LINK_paper_identify := $(CORE_LDLIBS)

PAPER := $(BUILD)/paper
# Both rigs: the reference one and the SARA-like one (1-axis sensors).
PAPER_RIGS := config/rig.yaml config/rig_sara.yaml
# rig_cots, the arm on devices one can buy (docs/devices.md): its figures come
# through contactd's own loop on the simulator's traffic of its devices
# (paper_detect --daemon): latency, false detections, the decoupling error.
PAPER_COTS := config/rig_cots.yaml
# The ten minutes of free motion (false detections) run in the background
# from the start, one per rig, while the rest goes on; their tables print at
# the end. PAPER_FREE_MIN shortens them (e.g. 1 for a quick look).
PAPER_FREE_MIN ?= 10
.PHONY: paper
paper: $(BIN)/paper_fig4 $(BIN)/paper_multi $(BIN)/paper_detect $(BIN)/contactd-sim $(BIN)/contactd $(BIN)/contactd-model \
       $(BUILD)/tools/python3
	@mkdir -p $(PAPER)
	@mkdir -p $(PAPER)/rate16k $(PAPER)/rig_sara
	@mkdir -p $(PAPER)/rig_cots
	@for r in $(PAPER_RIGS) $(PAPER_COTS); do n=$$(basename $$r .yaml); \
	  d=$$(case $$r in $(PAPER_COTS)) echo --daemon;; esac); \
	  ( $(BIN)/paper_detect $$d free $$r tests/scenarios/free_motion_long.yaml $(PAPER)/free_$$n.json $(PAPER_FREE_MIN) \
	    > $(PAPER)/free_$$n.txt 2>&1; echo $$? > $(PAPER)/free_$$n.rc ) & done; \
	set -e; \
	$(BIN)/paper_fig4 tests/scenarios/decoupling.yaml config/rig.yaml $(PAPER); \
	$(BIN)/paper_fig4 tests/scenarios/decoupling.yaml config/rig.yaml $(PAPER)/rate16k 16000 > /dev/null; \
	$(BIN)/paper_fig4 tests/scenarios/decoupling.yaml config/rig_sara.yaml $(PAPER)/rig_sara > $(PAPER)/rig_sara/fig4.txt; \
	sed 's/^/[rig_sara] /' $(PAPER)/rig_sara/fig4.txt; \
	python3 tests/paper/plot_fig4.py $(PAPER); \
	$(BIN)/contactd-sim tests/scenarios/multi_contact.yaml --out $(BUILD)/scenarios/multi_contact --no-samples; \
	$(BIN)/contactd --config config/rig.yaml --replay $(BUILD)/scenarios/multi_contact/can.log \
	  --output $(PAPER)/multi_contact_contactd.jsonl --streams residuals/8,events --lcm-log $(PAPER)/multi_contact_contactd.lcm; \
	$(BIN)/paper_multi tests/scenarios/multi_contact.yaml config/rig.yaml $(PAPER)/multi_contact_core.csv; \
	python3 tests/paper/multi_contact.py $(BUILD)/scenarios/multi_contact $(PAPER)/multi_contact_contactd.jsonl \
	  $(PAPER)/multi_contact_contactd.lcm $(PAPER) $(PAPER)/multi_contact_core.csv; \
	for r in $(PAPER_RIGS); do n=$$(basename $$r .yaml); \
	  $(BIN)/contactd-sim tests/scenarios/multi_contact.yaml --rig $$r --out $(BUILD)/scenarios/multi_contact@$$n \
	    --no-samples 2> /dev/null; \
	  $(BIN)/contactd --config $$r --replay $(BUILD)/scenarios/multi_contact@$$n/can.log \
	    --lcm-log $(PAPER)/demo_$$n.lcm > /dev/null 2>&1; \
	  $(BUILD)/tools/python3 tools/demo/summary.py $(PAPER)/demo_$$n.lcm $(BUILD)/scenarios/multi_contact@$$n \
	    --config $$r --label "demo scenario, $$r" --json $(PAPER)/demo_$$n.json; \
	  python3 tests/paper/accuracy.py $(PAPER) --rig $$r; \
	  python3 tests/paper/contacts.py $(PAPER) --rig $$r; \
	  $(BIN)/paper_detect steps $$r tests/paper/sites_$${n#rig_}.yaml $(PAPER)/latency_$$n.json; \
	done; \
	$(BIN)/paper_detect --daemon decouple $(PAPER_COTS) tests/scenarios/decoupling.yaml $(PAPER)/rig_cots/fig4.json; \
	$(BIN)/paper_detect --daemon steps $(PAPER_COTS) tests/paper/sites_cots.yaml $(PAPER)/latency_rig_cots.json; \
	$(BIN)/contactd-sim tests/scenarios/multi_contact.yaml --rig $(PAPER_COTS) --out $(BUILD)/scenarios/multi_contact@rig_cots \
	  --no-samples 2> /dev/null; \
	$(BIN)/contactd --config $(PAPER_COTS) --replay $(BUILD)/scenarios/multi_contact@rig_cots/can.log \
	  --lcm-log $(PAPER)/demo_rig_cots.lcm > /dev/null 2>&1; \
	$(BUILD)/tools/python3 tools/demo/summary.py $(PAPER)/demo_rig_cots.lcm $(BUILD)/scenarios/multi_contact@rig_cots \
	  --config $(PAPER_COTS) --label "demo scenario, $(PAPER_COTS)" --json $(PAPER)/demo_rig_cots.json; \
	wait; \
	for r in $(PAPER_RIGS) $(PAPER_COTS); do n=$$(basename $$r .yaml); cat $(PAPER)/free_$$n.txt; \
	  test "$$(cat $(PAPER)/free_$$n.rc)" = 0 || { echo "make paper: the free-motion run on $$r failed"; exit 1; }; done; \
	python3 tests/paper/summary.py $(PAPER) $(PAPER_RIGS) $(PAPER_COTS)

# The grasp: a 2 kg part held, with the payload commanded and not,
# weighed by identify_payload; identification of 0.5-3 kg parts against the
# simulator's truth.
GRASP := $(BUILD)/scenarios/grasp
# The held residual's maximum is taken over every tick (the default keeps 100 Hz).
GRASP_STREAMS := --streams residuals/1,contacts/1,events
.PHONY: paper-grasp
paper: paper-grasp
paper-grasp: $(BIN)/contactd-sim $(BIN)/contactd $(BIN)/paper_identify
	@mkdir -p $(PAPER)
	$(BIN)/contactd-sim tests/scenarios/grasp.yaml --out $(GRASP) --no-samples
	$(BIN)/contactd --quiet --config config/rig.yaml --replay $(GRASP)/can.log \
	  --commands tests/scenarios/commands/grasp.yaml --output $(GRASP)/commanded.jsonl $(GRASP_STREAMS)
	$(BIN)/contactd --quiet --config config/rig.yaml --replay $(GRASP)/can.log --output $(GRASP)/none.jsonl $(GRASP_STREAMS)
	$(BIN)/contactd --quiet --config config/rig.yaml --replay $(GRASP)/can.log \
	  --commands tests/paper/grasp_identify.yaml --output $(GRASP)/identify.jsonl $(GRASP_STREAMS)
	python3 tests/paper/grasp.py $(GRASP) $(PAPER) $(GRASP)/commanded.jsonl $(GRASP)/none.jsonl \
	  $(GRASP)/identify.jsonl
	$(BIN)/paper_identify tests/scenarios/grasp.yaml config/rig.yaml $(PAPER)/identify.json

