"""The daemon's own reading of a configuration: `contactd --check --json`
(LCM URL and channels, rates, buses, commands), for the tools that listen
to a running daemon. A configuration that only describes a robot (no
dbc:, buses: or devices:, as those in tests/published/) cannot run a
daemon: load() then says why in contactd's own words."""
import json
import os
import subprocess

from . import program
from .model import default_package_env


class DaemonConfigError(Exception):
    """One line: why contactd refuses the configuration."""


def load(config):
    """contactd --check --json of CONFIG, as a dict (see daemon/main.c)."""
    if not config or not os.path.exists(config):
        raise DaemonConfigError(f"{config}: no such configuration file")
    exe = program("contactd")
    try:
        r = subprocess.run([exe, "--check", "--json", "--config", config], capture_output=True, text=True,
                           timeout=300, env=default_package_env())
    except OSError as e:
        raise DaemonConfigError(f"cannot run {exe}: {e.strerror} (run make)")
    except subprocess.TimeoutExpired:
        raise DaemonConfigError(f"{exe} --check --config {config}: no answer in 300 s")
    if r.returncode != 0 or not r.stdout.strip():
        lines = [x for x in r.stderr.strip().splitlines() if x.startswith("contactd: ")]
        raise DaemonConfigError((lines[-1] if lines else f"contactd --check failed (exit {r.returncode})")
                                .removeprefix("contactd: "))
    try:
        return json.loads(r.stdout)
    except ValueError as e:
        raise DaemonConfigError(f"{exe} --check --json --config {config}: not JSON ({e})")
