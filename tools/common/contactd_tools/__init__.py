"""What contactd's Python tools (contactd-view, contactd-export, the plots,
the demo's helpers) share: the model as the daemon loads it (model.py, from
`contactd-model info`), the daemon's own reading of a configuration
(daemon_config.py, from `contactd --check --json`), the colour of each
segment (colors.py), messages as dicts and numpy columns (messages.py).
Logs are read with wire/lcmlog.py."""
import os

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))


def program(name):
    """The path of one of contactd's programs: the build tree's, else the
    one on PATH (an installed contactd)."""
    p = os.path.join(REPO, "build", "bin", name)
    if os.access(p, os.X_OK):
        return p
    import shutil
    return shutil.which(name) or p
