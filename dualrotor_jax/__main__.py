"""``python -m dualrotor_jax``: the ``dualrotor`` command; with no arguments, the
default study (run-up / run-down at the embedded defaults) into ``defaults.h5``."""

import sys

from ._cli import main

sys.exit(main(sys.argv[1:] or ["run"]))
