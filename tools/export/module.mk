# contactd-export: a contactd LCM log as MCAP for Foxglove
# (PyPI mcap, mcap-protobuf-support, foxglove-schemas-protobuf).

$(BIN)/contactd-export: tools/export/module.mk tools/view/module.mk | $(TOOLS_PYTHON)
	$(call py_launcher,tools/export/contactd_export.py)

BINS         += $(BIN)/contactd-export
