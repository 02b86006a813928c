"""Python source, for scripts run in a fresh interpreter by the tests: `specializations()`, the
number of compiled specializations of every compiled function of ancf loaded so far (a
warm-up has compiled everything an analysis needs when the analysis adds none)."""

SPECIALIZATIONS = """
import sys
from numba.core.dispatcher import Dispatcher

def specializations():
    return {
        (name, key): len(value.overloads)
        for name, module in list(sys.modules.items()) if name.startswith("ancf")
        for key, value in vars(module).items() if isinstance(value, Dispatcher)
    }
"""
