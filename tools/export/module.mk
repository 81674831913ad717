# contactd-export: a contactd LCM log as MCAP for Foxglove and Lichtblick
# (PyPI mcap, mcap-protobuf-support, foxglove-schemas-protobuf), or as a
# Rerun recording (PyPI rerun-sdk).

$(BIN)/contactd-export: tools/export/module.mk tools/view/module.mk | $(TOOLS_PYTHON)
	$(call py_launcher,tools/export/contactd_export.py)

BINS         += $(BIN)/contactd-export
BENCHES      += tools/export/bench_export.sh
