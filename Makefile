# contactd top-level build. One fragment per layer (<layer>/module.mk) adds its
# sources, binaries, unit-test runners, HIL tests, benchmarks and fuzzers to the
# lists below; this file holds only the shared rules.
#
#   make            the programs and libraries (what `make install` ships, the
#                   simulator and the tools)
#   make demo       only what the demo needs, then the demo
#   make test       unit tests (one Check runner per layer, test scripts), the
#                   fuzzers' smoke runs, the install check, then HIL tests on vcan
#   make fuzz       the libFuzzer targets (clang, sanitizers), each run FUZZ_SECONDS
#   make bench      benchmarks (figures printed and written to build/bench/)
#   make paper      the paper's experiments (build/paper/)
#   make install    PREFIX=/usr/local DESTDIR=
#   make deb        the Debian package in build/deb/
#   make clean
#
# WERROR=1 (set by CI) turns warnings into errors.

BUILD   ?= build
PREFIX  ?= /usr/local
DESTDIR ?=
OBJ     := $(BUILD)/obj
BIN     := $(BUILD)/bin
LIB     := $(BUILD)/lib
GEN     := $(BUILD)/gen

CC      ?= cc
CXX     ?= c++
PKGS    := lcm eigen3 ccd check urdfdom tinyxml2 assimp yaml-0.1 libsystemd libsodium

# pkg-config is asked once per package; a missing package stops the build
# with its name instead of a wall of compiler errors.
pkgcflags = $(shell pkg-config --cflags $(1) 2>/dev/null)
pkglibs   = $(shell pkg-config --libs $(1) 2>/dev/null)
ifneq ($(filter-out clean deps test demo deb format format-check,$(or $(MAKECMDGOALS),all)),)
missing := $(strip $(foreach p,$(PKGS),$(if $(shell pkg-config --exists $(p) && echo y),,$(p))))
ifneq ($(missing),)
$(error missing pkg-config packages: $(missing) -- run scripts/install-deps.sh)
endif
endif

WARN      := -Wall -Wextra
ifeq ($(WERROR),1)
WARN      += -Werror
endif
OPT       ?= -O2 -g
DEPFLAGS   = -MMD -MP
CPPFLAGS  += -D_GNU_SOURCE -I. -I$(GEN)
CFLAGS    += -std=gnu11 $(OPT) $(WARN) $(DEPFLAGS)
CXXFLAGS  += -std=c++17 $(OPT) $(WARN) $(DEPFLAGS) -DEIGEN_MPL2_ONLY
LDLIBS    += -lm -lpthread

# Filled by the fragments.
BINS         :=   # built by a plain `make`
PROGRAMS     :=   # linked by the one link rule below
UNIT_RUNNERS :=   # run by `make unit`: Check runners and test scripts
HIL_TESTS    :=   # what tests/hil needs built
SERVICE_TESTS :=  # what tests/service needs built
BENCHES      :=
FUZZERS      :=   # built by `make fuzz` and `make test` only
DEMO_BINS    :=   # what scripts/demo.sh runs
INSTALL_BINS :=
ALL_OBJS     :=

.PHONY: all
all:

# ---- unit tests: one convention ----------------------------------------------
# Every tests/unit/<layer>/test_<name>.c or .cpp defines `Suite *suite_<name>(void)`
# (extern "C" in C++) and joins the layer's one Check runner, build/bin/test_<layer>,
# whose list of suites is generated from the file names: adding a file is
# enough. The folder's other .c/.cpp files are helpers linked into the runner. A tests/unit/<layer>/test_<name>.sh is a test of its own, run from the
# repository root, ending with a line 'NAME: N passed, N failed'. The layer's
# fragment says what its runner links (and any flags its tests compile with):
#
#   $(eval $(call unit_runner,<layer>))
#   $(BIN)/test_<layer>: $(LIB)/libcontactd_<layer>.a
#   LINK_test_<layer> += ...
define unit_runner
UNIT_$(1)_SRCS  := $$(sort $$(wildcard tests/unit/$(1)/test_*.c tests/unit/$(1)/test_*.cpp))
UNIT_$(1)_NAMES := $$(basename $$(patsubst tests/unit/$(1)/test_%,%,$$(UNIT_$(1)_SRCS)))
UNIT_$(1)_HELP  := $$(filter-out $$(UNIT_$(1)_SRCS),$$(wildcard tests/unit/$(1)/*.c tests/unit/$(1)/*.cpp))
UNIT_$(1)_OBJS  := $$(patsubst %,$$(OBJ)/%.o,$$(UNIT_$(1)_SRCS) $$(UNIT_$(1)_HELP)) $$(OBJ)/tests/unit/$(1)/runner.c.o
# Remade every time (a removed file must leave the list); its date moves only
# when the list does.
$$(GEN)/tests/$(1)_suites.h: FORCE
	@mkdir -p $$(@D)
	@{ for n in $$(UNIT_$(1)_NAMES); do printf 'CD_SUITE(%s)\n' $$$$n; done; } > $$@.tmp
	@cmp -s $$@.tmp $$@ || mv $$@.tmp $$@; rm -f $$@.tmp
$$(OBJ)/tests/unit/$(1)/runner.c.o: tests/common/unit_runner.c $$(GEN)/tests/$(1)_suites.h
	@mkdir -p $$(@D)
	$$(CC) $$(CPPFLAGS) $$(CFLAGS) $$(call pkgcflags,check) -DCD_SUITES='"tests/$(1)_suites.h"' -c $$< -o $$@
$$(patsubst %,$$(OBJ)/%.o,$$(UNIT_$(1)_SRCS) $$(UNIT_$(1)_HELP)): CFLAGS += $$(call pkgcflags,check)
$$(patsubst %,$$(OBJ)/%.o,$$(UNIT_$(1)_SRCS) $$(UNIT_$(1)_HELP)): CXXFLAGS += $$(call pkgcflags,check)
$$(BIN)/test_$(1): $$(UNIT_$(1)_OBJS)
LINK_test_$(1) += $$(call pkglibs,check)
PROGRAMS     += $$(BIN)/test_$(1)
UNIT_RUNNERS += $$(BIN)/test_$(1) $$(sort $$(wildcard tests/unit/$(1)/test_*.sh))
endef

# Fragments may come in any order: libraries have fixed names
# ($(LIB)/libcontactd_<layer>.a) and lists are only read below.
include $(sort $(wildcard */module.mk */*/module.mk))

all: $(BINS)

# ---- the one link rule -------------------------------------------------------
# A program names its objects and our static libraries as prerequisites (any
# order: the libraries are linked as a group) and what it links after them in
# LINK_<its file name>:
#
#   PROGRAMS += $(BIN)/foo
#   $(BIN)/foo: $(OBJ)/x/foo.c.o $(LIB)/libcontactd_drivers.a
#   LINK_foo := $(call pkglibs,check)
#
# Other prerequisites (programs a test runs, order-only ones) are not linked.
# A C++ object or a library holding C++ makes it link with $(CXX).
CXX_LIBS := $(LIB)/libcontactd_core.a $(LIB)/libcontactd_daemon.a $(LIB)/libcontactd_sim.a
$(sort $(PROGRAMS)): %:
	@mkdir -p $(@D)
	$(if $(filter %.cpp.o $(CXX_LIBS),$^),$(CXX),$(CC)) $(LDFLAGS) -o $@ $(filter %.o,$^) \
	  -Wl,--start-group $(filter %.a,$^) -Wl,--end-group $(LINK_$(@F)) $(LDLIBS)

.PHONY: FORCE
FORCE:

# Every object waits for lcm-gen (order-only: cheap, and no include of a
# generated header can race it under -j).
$(OBJ)/%.c.o: %.c | $(LCM_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) -c $< -o $@

$(OBJ)/%.cpp.o: %.cpp | $(LCM_STAMP)
	@mkdir -p $(@D)
	$(CXX) $(CPPFLAGS) $(CXXFLAGS) -c $< -o $@

# Static libraries: a fragment names the members as prerequisites.
$(LIB)/%.a:
	@mkdir -p $(@D)
	rm -f $@
	ar rcs $@ $^

.PHONY: deps
deps:
	scripts/install-deps.sh

.PHONY: unit
# The runners smoke-run the fuzzers on their corpora.
unit: $(UNIT_RUNNERS) $(FUZZERS)
	@scripts/run-unit.sh $(UNIT_RUNNERS)

# make install into a scratch DESTDIR, checked file by file.
.PHONY: check-install
check-install: all
	tests/install/check.sh

# The unit and the Debian package under a real systemd: lintian on the
# package, then tests/service/run.sh (a clean Debian root booted in the
# user-mode kernel with its systemd; docs/service.md).
DEB_FILE = $(BUILD)/deb/contactd_$(shell dpkg-parsechangelog -l debian/changelog -S Version)_$(shell dpkg --print-architecture).deb
.PHONY: check-service
check-service: all $(SERVICE_TESTS)
	scripts/make-deb.sh $(BUILD)/deb
	tests/service/lintian.sh $(DEB_FILE)
	tests/service/run.sh $(DEB_FILE)

# The unit alone under a real systemd, in make test: the same checks on the
# host's own root (an overlay of it), without the package.
.PHONY: check-service-unit
check-service-unit: all $(SERVICE_TESTS)
	tests/service/run.sh --unit

.PHONY: hil
hil: all $(HIL_TESTS)
	tests/hil/uml_xstate_check.sh
	tests/hil/run.sh

JOBS ?= $(shell nproc 2>/dev/null || echo 2)

# Everything the tests run, built in one parallel make.
.PHONY: tests
tests: $(BINS) $(UNIT_RUNNERS) $(HIL_TESTS) $(SERVICE_TESTS) $(FUZZERS)

.PHONY: test
test:
	scripts/install-deps.sh
	$(MAKE) -j$(JOBS) tests
	$(MAKE) unit
	$(MAKE) check-install
	$(MAKE) check-service-unit
	$(MAKE) hil

# The README's first command: the main job on the reference rig, built from
# only what it runs.
.PHONY: demo demo-bins
demo:
	scripts/install-deps.sh
	$(MAKE) -j$(JOBS) demo-bins
	scripts/demo.sh
demo-bins: $(DEMO_BINS)

.PHONY: bench
bench: $(BENCHES)
	@scripts/run-bench.sh $(BUILD)/bench $(BENCHES)

.PHONY: fuzz fuzzers
FUZZ_SECONDS ?= 60
fuzzers: $(FUZZERS)
fuzz: $(FUZZERS)
	@set -e; for f in $(FUZZERS); do echo "== $$f ($(FUZZ_SECONDS) s)"; \
	  mkdir -p $(BUILD)/fuzz/$$(basename $$f); \
	  $$f -max_total_time=$(FUZZ_SECONDS) $(BUILD)/fuzz/$$(basename $$f) tests/fuzz/corpus/$$(basename $$f); done

# The reference rig goes to PREFIX/share/contactd (the daemon's default) and,
# as an example to edit, to /etc/contactd with the URDF and DBC beside it so
# its relative paths resolve there too. contactd is rebuilt when PREFIX
# differs from the one it was built with (daemon/module.mk). The unit and the
# sysusers entry go where systemd looks under PREFIX (/usr/local/lib/... and
# /usr/lib/... both are); the Debian package puts the unit in /lib/systemd/system.
RIG_FILES     := config/rig.urdf config/rig.dbc config/rig.yaml config/rig-protocol.md config/LICENSE.panda
# The device profiles (docs/devices.md), as data to start a configuration from.
PROFILE_DIRS  := $(patsubst %/,%,$(sort $(dir $(wildcard config/profiles/*/*))))
DOC_FILES     := README.md $(sort $(wildcard docs/*.md docs/*.png))
SYSTEMDUNITDIR ?= $(PREFIX)/lib/systemd/system
SYSUSERSDIR   ?= $(PREFIX)/lib/sysusers.d
PYTHONDIR     ?= $(PREFIX)/lib/python3/dist-packages
JAVADIR       ?= $(PREFIX)/share/java
# The version is debian/changelog's first entry (the Java types' jar carries it).
VERSION       := $(shell sed -n '1s/^[^(]*(\([^)]*\)).*/\1/p' debian/changelog)

# What make install ships, built (the Debian package's build step).
.PHONY: install install-built
install-built: $(INSTALL_BINS) $(LCM_JAR) $(LCM_STAMP)
install: install-built
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(SYSTEMDUNITDIR) $(DESTDIR)$(SYSUSERSDIR) \
	           $(DESTDIR)$(PREFIX)/share/contactd $(DESTDIR)$(PREFIX)/share/doc/contactd/docs \
	           $(DESTDIR)$(PYTHONDIR)/contactd $(DESTDIR)$(JAVADIR) $(DESTDIR)/etc/contactd
	install -m 755 $(INSTALL_BINS) $(DESTDIR)$(PREFIX)/bin/
	install -m 644 $(RIG_FILES) $(DESTDIR)$(PREFIX)/share/contactd/
	install -m 644 config/rig.yaml $(DESTDIR)/etc/contactd/contactd.yaml.example
	install -m 644 config/rig.urdf config/rig.dbc $(DESTDIR)/etc/contactd/
	for d in $(PROFILE_DIRS); do t=$(DESTDIR)$(PREFIX)/share/contactd/$${d#config/}; \
	  install -d $$t && install -m 644 $$(find $$d -maxdepth 1 -type f) $$t/ || exit 1; done
	sed 's|@PREFIX@|$(PREFIX)|g' config/contactd.service > $(DESTDIR)$(SYSTEMDUNITDIR)/contactd.service
	chmod 644 $(DESTDIR)$(SYSTEMDUNITDIR)/contactd.service
	install -m 644 config/contactd.sysusers $(DESTDIR)$(SYSUSERSDIR)/contactd.conf
	install -m 644 README.md $(DESTDIR)$(PREFIX)/share/doc/contactd/
	install -m 644 $(filter docs/%,$(DOC_FILES)) $(DESTDIR)$(PREFIX)/share/doc/contactd/docs/
	install -m 644 $(GEN)/python/contactd/*.py $(DESTDIR)$(PYTHONDIR)/contactd/
	install -m 644 $(LCM_JAR) $(DESTDIR)$(JAVADIR)/contactd-lcmtypes-$(VERSION).jar
	ln -sf contactd-lcmtypes-$(VERSION).jar $(DESTDIR)$(JAVADIR)/contactd-lcmtypes.jar

# The Debian package (debian/), built by dpkg-buildpackage from a copy of
# this tree in a build directory of its own: build/deb/contactd_VERSION_ARCH.deb.
.PHONY: deb
deb:
	scripts/make-deb.sh $(BUILD)/deb

# ---- sanitizers and a second compiler ----------------------------------------
# make check-sanitize (after `make tests`):
#  - check-asan: the unit runners built with ASan and UBSan (build/asan/) and
#    run, the fuzzers' smoke runs left out (tag "fuzz": the fuzzers are
#    sanitized builds of their own, run by make unit);
#  - check-tsan: the daemon's threads (suites threads and ring) under TSan
#    (build/tsan/), without address randomization (TSan's shadow memory needs
#    the layout it expects on kernels with more random bits);
#  - check-clang: the programs and the test runners compiled by clang with
#    warnings as errors (build/clang/).
# The runners run from the repository root and call the plain build's
# programs (build/bin/contactd, ...). The allocation proofs count through the
# sanitizers' hooks there (tests/common/alloc_hooks.h).
SAN_ASAN    := -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer
SAN_TSAN    := -fsanitize=thread
SAN_RUNNERS := test_drivers test_daemon test_core test_tools test_sim
.PHONY: check-sanitize check-asan check-tsan check-clang programs-and-tests
programs-and-tests: $(BINS) $(filter $(BIN)/%,$(UNIT_RUNNERS)) $(HIL_TESTS) $(SERVICE_TESTS)
check-sanitize: check-asan check-tsan check-clang
check-asan:
	+$(MAKE) -j$(JOBS) BUILD=$(BUILD)/asan OPT="-O1 -g $(SAN_ASAN) -DCD_TEST_SANITIZED" LDFLAGS="$(SAN_ASAN)" \
	  $(addprefix $(BUILD)/asan/bin/,$(SAN_RUNNERS))
	ASAN_OPTIONS=detect_leaks=0:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 CK_EXCLUDE_TAGS=fuzz \
	  scripts/run-unit.sh $(addprefix $(BUILD)/asan/bin/,$(SAN_RUNNERS))
check-tsan:
	+$(MAKE) -j$(JOBS) BUILD=$(BUILD)/tsan OPT="-O1 -g $(SAN_TSAN) -DCD_TEST_SANITIZED" LDFLAGS="$(SAN_TSAN)" \
	  $(BUILD)/tsan/bin/test_daemon
	@set -e; for s in threads ring; do echo "== TSan: test_daemon, suite $$s"; \
	  TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1 CK_RUN_SUITE=$$s \
	  setarch $$(uname -m) -R $(BUILD)/tsan/bin/test_daemon; done
check-clang:
	+$(MAKE) -j$(JOBS) BUILD=$(BUILD)/clang CC=clang CXX=clang++ WERROR=1 programs-and-tests

# C and C++ layout (.clang-format). `make format` rewrites the tree's sources
# in place; `make format-check` lists the files that differ and fails if any
# does (for CI once the tree has been formatted). FORMAT_FILES narrows either.
CLANG_FORMAT ?= clang-format
FORMAT_FILES ?= $(shell git ls-files '*.c' '*.h' '*.cpp' '*.hpp' 2>/dev/null)
.PHONY: format format-check
format:
	$(CLANG_FORMAT) -i $(FORMAT_FILES)
format-check:
	@bad=0; for f in $(FORMAT_FILES); do \
	  $(CLANG_FORMAT) $$f | cmp -s - $$f || { echo "format-check: $$f differs from .clang-format"; bad=1; }; \
	done; exit $$bad

.PHONY: clean
clean:
	rm -rf $(BUILD)

-include $(shell find $(OBJ) $(FUZZ_OBJ) -name '*.d' 2>/dev/null)
