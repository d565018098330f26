"""The former module of the results' rendering, kept as an import path: the code lives in the
package :mod:`dlam.eval.results` (the store, cells, the σ/ρ rule, the tables, the claims, the
sections)."""

from dlam.eval.results import *  # noqa: F403
from dlam.eval.results import __all__  # noqa: F401
