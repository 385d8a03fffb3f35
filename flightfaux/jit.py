"""Compiled code: the decorator of every per-step kernel, and :func:`compose`.

Kernels are numba functions compiled once per machine and cached on disk.  numba
checks a cached function against its own source file only: a caller whose file did
not change keeps the compiled code of a callee in another file even after that
file changed.  flightfaux's kernels call across files (a cascade calls the models'
matrices, the flight step calls the plant's and the policy's kernels), so their
cache lives in ``__pycache__/numba-<hash>`` beside each source file, the hash
taken over every source file of the package: an edit anywhere in it recompiles all
kernels, never a stale mix.

:func:`compose` is how a per-step procedure is written once and run two ways.  A
*definition* is a plain function that calls its parts through global names
(``OUTER``, ``LINK``, ...); binding those names to compiled kernels and compiling
the result gives the fast path, binding them to Python callables gives the plain
path that tests hold the fast one against.
"""

from __future__ import annotations

import hashlib
import os
import types
from pathlib import Path

import numba
from numba.core import caching

PACKAGE_DIR = Path(__file__).resolve().parent
KERNEL_OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy"}


def _source_hash() -> str:
    """A hash of every package source: kernels also freeze the module constants they read
    (state indices, status codes), wherever those are defined."""
    h = hashlib.sha256()
    for path in sorted(PACKAGE_DIR.rglob("*.py")):
        h.update(str(path.relative_to(PACKAGE_DIR)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


SOURCE_HASH = _source_hash()


# Public names since numba 0.61 or so; the underscored ones before.
_InTree = getattr(caching, "InTreeCacheLocator", None) or caching._InTreeCacheLocator
_CacheImpl = getattr(caching, "CacheImpl", None) or caching._CacheImpl


class _SourceKeyedLocator(_InTree):
    """numba's in-tree cache, one folder per :data:`SOURCE_HASH`, for this package's files only."""

    def __init__(self, py_func, py_file):
        super().__init__(py_func, py_file)
        self._cache_path = os.path.join(self._cache_path, f"numba-{SOURCE_HASH}")

    @classmethod
    def from_function(cls, py_func, py_file):
        if not Path(py_file).resolve().is_relative_to(PACKAGE_DIR):
            return None
        return super().from_function(py_func, py_file)


if _SourceKeyedLocator not in _CacheImpl._locator_classes:
    _CacheImpl._locator_classes.insert(0, _SourceKeyedLocator)


def kernel(fn=None, *, inline: bool = False, allocates: bool = True):
    """Compile ``fn`` with numba (cached on disk, GIL released, numpy's float semantics).

    ``inline=True`` for the small glue of a composed step (reading a state, copying a row):
    numba then inlines it into its callers, where a call would cost more than its body.
    ``allocates=False`` for a kernel that creates no array: it is compiled without numba's
    reference counting, which otherwise costs a call for every array it touches.
    """
    options = {**KERNEL_OPTIONS, **({"inline": "always"} if inline else {}),
               **({} if allocates else {"_nrt": False})}
    if fn is None:
        return numba.njit(**options)
    return numba.njit(**options)(fn)


def _identity(part) -> str:
    """What names a part in a composition's cache key: a function by where it is defined."""
    fn = getattr(part, "py_func", part)
    if callable(fn):
        return f"{fn.__module__}.{fn.__qualname__}"
    return repr(part)


def compose(definition, *, compiled: bool, inline: bool = False, key: str = "", **parts):
    """``definition`` with its global names ``parts`` bound; compiled with :func:`kernel` if asked.

    A compiled composition is cached under a name made from its parts (and ``key``), so that
    two compositions of one definition never share a cache entry; ``inline`` as for
    :func:`kernel`.  Cached separately, a composition whose arguments are a user's types
    leaves no trace in another's cache (numba reads every signature of a cache index, and
    a type whose module another process cannot import would break that process).
    """
    unused = [p for p in parts if p not in definition.__code__.co_names]
    if unused:
        raise ValueError(f"compose: {definition.__name__} does not use {', '.join(unused)}")
    scope = dict(definition.__globals__)
    scope.update(parts)
    fn = types.FunctionType(definition.__code__, scope, definition.__name__,
                            definition.__defaults__, definition.__closure__)
    key = ";".join([key] + [f"{name}={_identity(part)}" for name, part in sorted(parts.items())])
    fn.__qualname__ = f"{definition.__qualname__}_{hashlib.sha256(key.encode()).hexdigest()[:12]}"
    fn.__doc__ = definition.__doc__
    fn.__module__ = definition.__module__
    return kernel(fn, inline=inline) if compiled else fn


def entry(dispatcher, *args):
    """``dispatcher`` compiled (or loaded) for the types of ``args``, as a function that takes
    arguments of exactly those types and skips numba's dispatch on them.

    A flight loop calls its step 120 times a simulated second with the same argument
    types; typing them on every call costs about half a microsecond.  Where numba's
    compile API answers otherwise, the dispatcher itself is returned.
    """
    compiled = dispatcher.compile(tuple(numba.typeof(a) for a in args))
    return compiled if callable(compiled) else dispatcher


def compiled_here(definition) -> bool:
    """Whether some composition of ``definition`` is cached for these sources (to warn of a
    long first compile before it starts)."""
    folder = Path(definition.__code__.co_filename).parent / "__pycache__" / f"numba-{SOURCE_HASH}"
    stem = Path(definition.__code__.co_filename).stem
    return any(folder.glob(f"{stem}.{definition.__qualname__}_*.nbi"))
