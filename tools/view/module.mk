# contactd-view: the robot, its contacts and residuals in a web
# browser, from an LCM log or live. Python (build/tools/python3) serves the
# page; the page's libraries (three.js, urdf-loader, uPlot) and the browser
# test's driver (playwright-core) come from npm at the versions of
# tools/view/package-lock.json into build/view/node_modules
# (tools/view/install-js.sh, also run by scripts/install-deps.sh).

VIEW_VENDOR := $(BUILD)/view/node_modules/.package-lock.json
$(VIEW_VENDOR): tools/view/package.json tools/view/package-lock.json
	tools/view/install-js.sh $(abspath $(BUILD)/view)
	@touch $@

# Launchers: the interpreter scripts/install-deps.sh equipped, the sources here.
define py_launcher
	@mkdir -p $(@D)
	printf '#!/bin/sh\nexec "%s" "%s" "$$@"\n' "$(abspath $(TOOLS_PYTHON))" "$(CURDIR)/$(1)" > $@
	chmod +x $@
endef

$(BIN)/contactd-view: tools/view/module.mk | $(TOOLS_PYTHON) $(VIEW_VENDOR)
	$(call py_launcher,tools/view/contactd_view.py)

BINS         += $(BIN)/contactd-view $(VIEW_VENDOR)
# The browser test (tests/unit/tools/test_view_browser.sh) runs on the host (in
# a network namespace of its own), not in the CAN environment: chromium does
# not belong in the user-mode kernel.
HIL_TESTS    += $(BIN)/contactd-view
BENCHES      += tools/view/bench_live.sh
