# contactd top-level build. One fragment per layer (<layer>/module.mk) adds its
# sources, binaries, unit-test runners, HIL tests, benchmarks and fuzzers to the
# lists below; this file holds only the shared rules.
#
#   make            build everything
#   make test       unit tests (Check, one runner per layer), the install check,
#                   then HIL tests on vcan
#   make bench      benchmarks (figures printed and written to build/bench/)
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
ifneq ($(filter-out clean deps test demo deb,$(or $(MAKECMDGOALS),all)),)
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
BINS         :=
UNIT_RUNNERS :=
HIL_TESTS    :=
BENCHES      :=
FUZZERS      :=
INSTALL_BINS :=
ALL_OBJS     :=

.PHONY: all
all:

# Fragments may come in any order: libraries have fixed names
# ($(LIB)/libcontactd_<layer>.a) and lists are only read below.
include $(sort $(wildcard */module.mk */*/module.mk))

all: $(BINS) $(UNIT_RUNNERS) $(HIL_TESTS)

# Every object waits for lcm-gen (order-only: cheap, and no include of a
# generated header can race it under -j).
$(OBJ)/%.c.o: %.c | $(LCM_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) -c $< -o $@

$(OBJ)/%.cpp.o: %.cpp | $(LCM_STAMP)
	@mkdir -p $(@D)
	$(CXX) $(CPPFLAGS) $(CXXFLAGS) -c $< -o $@

# Static libraries: $(call archive,...) keeps the rule in one place.
$(LIB)/%.a:
	@mkdir -p $(@D)
	rm -f $@
	ar rcs $@ $^

.PHONY: deps
deps:
	scripts/install-deps.sh

.PHONY: unit
unit: $(UNIT_RUNNERS)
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
check-service: all
	scripts/make-deb.sh $(BUILD)/deb
	tests/service/lintian.sh $(DEB_FILE)
	tests/service/run.sh $(DEB_FILE)

.PHONY: hil
hil: all
	tests/hil/uml_xstate_check.sh
	tests/hil/run.sh

JOBS ?= $(shell nproc 2>/dev/null || echo 2)

.PHONY: test
test:
	scripts/install-deps.sh
	$(MAKE) -j$(JOBS) all
	$(MAKE) unit
	$(MAKE) check-install
	$(MAKE) hil

# The README's first command: the main job on the reference rig.
.PHONY: demo
demo:
	scripts/install-deps.sh
	$(MAKE) -j$(JOBS) all
	scripts/demo.sh

.PHONY: bench
bench: $(BENCHES)
	@scripts/run-bench.sh $(BUILD)/bench $(BENCHES)

.PHONY: fuzz
FUZZ_SECONDS ?= 60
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
DOC_FILES     := README.md $(sort $(wildcard docs/*.md docs/*.png))
SYSTEMDUNITDIR ?= $(PREFIX)/lib/systemd/system
SYSUSERSDIR   ?= $(PREFIX)/lib/sysusers.d
PYTHONDIR     ?= $(PREFIX)/lib/python3/dist-packages
JAVADIR       ?= $(PREFIX)/share/java
# The version is debian/changelog's first entry (the Java types' jar carries it).
VERSION       := $(shell sed -n '1s/^[^(]*(\([^)]*\)).*/\1/p' debian/changelog)

.PHONY: install
install: $(INSTALL_BINS) $(LCM_JAR) $(LCM_STAMP)
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(SYSTEMDUNITDIR) $(DESTDIR)$(SYSUSERSDIR) \
	           $(DESTDIR)$(PREFIX)/share/contactd $(DESTDIR)$(PREFIX)/share/doc/contactd/docs \
	           $(DESTDIR)$(PYTHONDIR)/contactd $(DESTDIR)$(JAVADIR) $(DESTDIR)/etc/contactd
	install -m 755 $(INSTALL_BINS) $(DESTDIR)$(PREFIX)/bin/
	install -m 644 $(RIG_FILES) $(DESTDIR)$(PREFIX)/share/contactd/
	install -m 644 config/rig.yaml $(DESTDIR)/etc/contactd/contactd.yaml.example
	install -m 644 config/rig.urdf config/rig.dbc $(DESTDIR)/etc/contactd/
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

.PHONY: clean
clean:
	rm -rf $(BUILD)

-include $(shell find $(OBJ) -name '*.d' 2>/dev/null)
