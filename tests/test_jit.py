"""compose() binds a definition's parts, compiled or plain; the cache is keyed by the sources."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from flightfaux import jit


def on_disk(dispatcher) -> bool:
    """Whether a compiled function has its cache index on disk (numba's layout, not public API)."""
    return os.path.exists(dispatcher._cache._cache_file._index_path)


def scaled(a):
    """A definition: its part SCALE is bound by compose."""
    return SCALE(a) + 1.0  # noqa: F821


@jit.kernel
def twice(a):
    return 2.0 * a


@jit.kernel
def thrice(a):
    return 3.0 * a


def test_compiled_and_plain_compositions_compute_alike():
    a = np.arange(5.0)
    compiled = jit.compose(scaled, compiled=True, SCALE=twice)
    plain = jit.compose(scaled, compiled=False, SCALE=lambda v: 2.0 * v)
    np.testing.assert_array_equal(compiled(a), plain(a))
    np.testing.assert_array_equal(compiled(a), 2.0 * a + 1.0)
    assert hasattr(compiled, "py_func") and not hasattr(plain, "py_func")


def test_two_compositions_of_one_definition_are_two_functions():
    a = np.arange(3.0)
    by2 = jit.compose(scaled, compiled=True, SCALE=twice)
    by3 = jit.compose(scaled, compiled=True, SCALE=thrice)
    assert by2.__qualname__ != by3.__qualname__  # their cache entries differ
    np.testing.assert_array_equal(by3(a), 3.0 * a + 1.0)
    np.testing.assert_array_equal(by2(a), 2.0 * a + 1.0)
    # The same parts, the same name: a composition is found again in the cache.
    assert jit.compose(scaled, compiled=True, SCALE=twice).__qualname__ == by2.__qualname__


def test_compose_refuses_a_part_the_definition_does_not_call():
    with pytest.raises(ValueError, match="does not use OFFSET"):
        jit.compose(scaled, compiled=False, SCALE=twice, OFFSET=thrice)


def test_entry_calls_the_compiled_function_directly():
    fn = jit.entry(twice, np.zeros(2))
    np.testing.assert_array_equal(fn(np.ones(2)), [2.0, 2.0])


def test_the_package_cache_is_kept_per_version_of_the_sources():
    from flightfaux import kernels

    kernels.matmul(np.eye(2), np.eye(2))
    here = os.path.join(os.path.dirname(kernels.__file__), "__pycache__")
    keyed = os.path.join(here, f"numba-{jit.SOURCE_HASH}")
    assert any(n.startswith("kernels.matmul-") and n.endswith(".nbi") for n in os.listdir(keyed))
    # Not in numba's own place beside the source, where a stale callee could be found.
    assert not any(n.startswith("kernels.matmul-") for n in os.listdir(here))
    # A function outside the package keeps numba's usual place.
    twice(np.zeros(1))
    assert on_disk(twice)
    assert "numba-" not in twice._cache._cache_file._index_path


def test_an_edit_to_a_kernel_source_changes_the_cache_folder(tmp_path):
    # A copy of the package whose one kernel file changes: the hash, and so the folder, differ.
    script = textwrap.dedent("""
        import sys
        sys.path.insert(0, sys.argv[1])
        from flightfaux import jit
        print(jit.SOURCE_HASH)
    """)
    import shutil

    copy = tmp_path / "pkg"
    shutil.copytree(os.path.dirname(jit.__file__), copy / "flightfaux",
                    ignore=shutil.ignore_patterns("__pycache__"))
    run = [sys.executable, "-c", script, str(copy)]
    first = subprocess.run(run, capture_output=True, text=True, check=True).stdout.strip()
    kernels = copy / "flightfaux" / "kernels.py"
    kernels.write_text(kernels.read_text() + "\n# an edit\n")
    second = subprocess.run(run, capture_output=True, text=True, check=True).stdout.strip()
    assert first == jit.SOURCE_HASH and second != first


def test_on_disk_tells_a_compiled_function_from_one_still_to_compile(tmp_path, monkeypatch):
    (tmp_path / "tiny_kernel.py").write_text(
        "from numba import njit\n\n@njit(cache=True)\ndef twice(x):\n    return 2.0 * x\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    import tiny_kernel

    assert not on_disk(tiny_kernel.twice)  # nothing compiled in this fresh folder yet
    assert tiny_kernel.twice(1.5) == 3.0
    assert on_disk(tiny_kernel.twice)
