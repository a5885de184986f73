"""The kernels compiled without reference counting return no array.

``jitable`` (:mod:`pwlcomp._jit`) compiles a kernel without numba's reference
counting unless it asks for it (``nrt=True``). numba itself refuses such a
kernel if it allocates; what it cannot see is a kernel returning one of its
array arguments to a caller that counts references: that caller would release
the array once too often (freed while still in use), or, the other way round,
a counted kernel's returned array would never be released by an uncounted
caller. So no uncounted kernel returns one of its array arguments (as its
docstring types them), or a slice of one: checked here on its body. The last
test plants an offending kernel to show the check catches it.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
import textwrap

import numpydoc.docscrape as npd
import pytest

import pwlcomp
from pwlcomp._jit import NRT_FREE

# every module, so that every kernel is registered
for info in pkgutil.walk_packages(pwlcomp.__path__, "pwlcomp."):
    if not info.name.endswith("__main__"):
        importlib.import_module(info.name)

ARRAY = ("ndarray", "array")


def problems(func) -> list[str]:
    """Why ``func`` may not be compiled without reference counting (empty: it may).

    It may not return one of its array arguments (as documented under
    ``Parameters``), or a slice of one: that is the array numba would not
    count. A new array cannot be returned, numba refuses to allocate there.
    """
    doc = npd.FunctionDoc(func)
    arrays = {p.name for p in doc["Parameters"] if any(a in p.type for a in ARRAY)}
    arrays = {n.strip() for p in arrays for n in p.split(",")}
    out = []
    tree = ast.parse(textwrap.dedent(inspect.getsource(func)))
    for node in ast.walk(tree):
        if isinstance(node, ast.Return) and node.value is not None:
            todo = [node.value]
            while todo:          # what the value can be: a tuple's items, either branch
                v = todo.pop()
                if isinstance(v, ast.Tuple):
                    todo += v.elts
                elif isinstance(v, ast.IfExp):
                    todo += [v.body, v.orelse]
                elif isinstance(v, ast.Subscript) and isinstance(v.slice, ast.Slice):
                    todo.append(v.value)
                elif isinstance(v, ast.Name) and v.id in arrays:
                    out.append(f"returns its array argument {v.id!r}")
    return out


def test_every_module_of_kernels_registers_some():
    # the sampled loop's kernels: the controller's step, the NN, the actuator, the plant
    names = {name.rsplit(".", 1)[1] for name in NRT_FREE}
    assert {"controller_step", "nn_update_into", "nn_derivatives_into", "actuator_sample",
            "pwl_map", "plant_step", "observer_step"} <= names
    # and the allocating ones are counted
    assert not {"nn_derivatives", "adaptive_rates_into", "adaptive_inverse_output"} & names


@pytest.mark.parametrize("name", sorted(NRT_FREE))
def test_an_uncounted_kernel_returns_no_array(name):
    assert problems(NRT_FREE[name]) == []


def test_the_check_catches_a_kernel_returning_its_array():
    def bad(out, x):
        """Write ``x`` into ``out``.

        Parameters
        ----------
        out : numpy.ndarray
            Where it goes.
        x : float
            The value.

        Returns
        -------
        numpy.ndarray
            ``out``.
        """
        out[0] = x
        return out[1:] if x > 0 else out

    assert problems(bad) == ["returns its array argument 'out'"] * 2
