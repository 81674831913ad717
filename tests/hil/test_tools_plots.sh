#!/usr/bin/env bash
# The LCM-log plots: PNGs and a summary that accounts for a synthetic log.
. "$(dirname "$0")/../unit/tools/env.sh"
MPLBACKEND=Agg MPLCONFIGDIR=$(mktemp -d) exec "$PY" tests/unit/tools/check_plots.py "$PY" tools/plots/contactd_plots.py
