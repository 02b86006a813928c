"""Compiled functions that take the implementation for the type of their first argument.

An element type, a constraint kind or a linear solver is a NamedTuple class of arrays; a generic
function is called on such a tuple from compiled code, and Numba picks, at compile time, the
kernel registered for its class. This is how assembly, the Newton loop and the solvers call the
kernels of element types and solvers that they do not import. By default a kernel is compiled
once for each signature and called: Numba compiles an inlined kernel whole anyway, to type it, and
then types and compiles it again in every caller. The element kernels, called for every batch of
elements, are inlined (a call increments the reference count of every array it is passed).
"""

import inspect

from numba.extending import overload


def generic(stub=None, *, inline="never"):
    """Make the stub `name(data, ...)` a generic compiled function: `name.register(cls)` decorates a
    plain Python function with the stub's arguments (same names) as its kernel for data of the
    NamedTuple class cls. inline="always" compiles the kernel into each caller instead (for one
    called in a hot loop, or one that returns a compile-time constant)."""
    if stub is None:
        return lambda stub: generic(stub, inline=inline)
    kernels: dict[type, object] = {}
    names = list(inspect.signature(stub).parameters)

    def choose(data):
        kernel = kernels.get(getattr(data, "instance_class", None))
        if kernel is None:
            raise TypeError(f"{stub.__name__}: nothing is registered for {data}")
        return kernel

    # the typing function must have the stub's own arguments
    namespace = {"choose": choose}
    exec(f"def select({', '.join(names)}):\n    return choose({names[0]})\n", namespace)
    overload(stub, inline=inline, jit_options={"cache": True})(namespace["select"])

    def register(cls):
        def decorate(kernel):
            if list(inspect.signature(kernel).parameters) != names:
                raise TypeError(f"{kernel.__name__} must take the arguments of {stub.__name__}: {names}")
            kernels[cls] = kernel
            return kernel

        return decorate

    stub.register = register
    return stub
