"""The ``dualrotor`` command line (entry point :func:`main`)."""

from .main import main as main
