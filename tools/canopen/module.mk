# contactd-canopen: CANopen nodes configured outside the daemon (PyPI canopen):
# an EDS and a mapping into the DBC and YAML the daemon reads, the mapping
# written and checked over SDO (docs/devices.md).

$(BIN)/contactd-canopen: tools/canopen/module.mk tools/view/module.mk | $(TOOLS_PYTHON)
	$(call py_launcher,tools/canopen/contactd_canopen.py)

BINS         += $(BIN)/contactd-canopen
HIL_TESTS    += $(BIN)/contactd-canopen

# The DBCs and YAML fragments contactd-canopen makes of the mappings shipped
# in config/ (tests/unit/tools/test_canopen.sh checks they are up to date).
CANOPEN_MAPPINGS := config/profiles/cia402/cia402_mapping.yaml $(wildcard config/rig_cots/drives_can*.canopen.yaml)
.PHONY: profiles
profiles: | $(TOOLS_PYTHON)
	@for m in $(CANOPEN_MAPPINGS); do \
	  case $$m in *cia402_mapping.yaml) b=$${m%_mapping.yaml};; *) b=$${m%.canopen.yaml};; esac; \
	  $(TOOLS_PYTHON) tools/canopen/contactd_canopen.py generate $$m --dbc $$b.dbc --yaml $$b.yaml || exit 1; done
