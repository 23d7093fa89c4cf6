"""The project's numba decorators (:mod:`navexp.kernels.jit`): a kernel's code has no
wrapper for calls from Python, a call from Python runs a twin that has one, and the
two never share a cache entry."""

import os
import shutil
import subprocess
import sys

import numba
import pytest
from numba import types
from numba.core import event

from navexp.bench.benchmark import compile_parts
from navexp.kernels import geometry, stage_twice
from navexp.kernels.binding import bind
from navexp.kernels.jit import jit, kernel_cache_dir
from tests.helpers.pipelines import ROOT


def _inner(x):
    return 2.0 * x + 1.0


def _outer(x):
    return inner(x) + inner(-x)


inner = jit(_inner)
outer = jit(_outer)


def test_a_kernel_called_by_kernels_compiles_no_wrapper():
    assert outer(3.0) == _inner(3.0) + _inner(-3.0) == 2.0
    (compiled,) = inner.overloads.values()  # only as outer's callee, never from Python
    ir = compiled.library.get_llvm_str()
    assert compiled.fndesc.mangled_name in ir
    assert compiled.fndesc.llvm_cpython_wrapper_name not in ir
    assert compiled.fndesc.llvm_cfunc_wrapper_name not in ir
    assert "_python_twin" not in inner.__dict__
    (twin,) = outer.python_twin().overloads.values()  # outer was called from Python
    assert twin.fndesc.llvm_cpython_wrapper_name in twin.library.get_llvm_str()


def _times(x, k):
    return x * k


def _times_three_ways(x, k):
    return times(x, 3) + times(x, k) + times(x, 0)  # constants and a variable


def _choose(flag, a, b):
    return a if flag else b


def _choose_both(a, b):
    return choose(True, a, b) - choose(False, a, b)


def _nth(pair, i):
    return pair[i]  # a tuple of two types: only a constant index can be typed


def _second(x):
    return nth((1, x), 1)


def _sum_of_pair(pair):
    return pair[0] + pair[1]


def _sums_of_pairs(k):
    return sum_of_pair((-1, -1)) + sum_of_pair((2, 3)) + sum_of_pair((k, k))  # equal, unequal


times = jit(_times)
times_three_ways = jit(_times_three_ways)
choose = jit(_choose)
choose_both = jit(_choose_both)
nth = jit(_nth)
second = jit(_second)
sum_of_pair = jit(_sum_of_pair)
sums_of_pairs = jit(_sums_of_pairs)


def test_an_integer_constant_at_a_call_site_is_no_compile_of_its_own():
    assert times_three_ways(2.0, 5) == 16.0
    assert list(times.overloads) == [(types.float64, types.int64)]  # not Literal[int](3), (0)
    assert sums_of_pairs(4) == -2 + 5 + 8  # and in a tuple of constants, equal or not
    assert list(sum_of_pair.overloads) == [(types.UniTuple(types.int64, 2),)]
    assert choose_both(5.0, 2.0) == 3.0  # a flag: one compile for each of its two values
    assert sorted(map(str, choose.overloads)) == [
        "(Literal[bool](False), float64, float64)",
        "(Literal[bool](True), float64, float64)",
    ]
    assert second(2.5) == 2.5  # a kernel that needs its constant still gets it
    assert [str(sig[1]) for sig in nth.overloads] == ["Literal[int](1)"]


def _apply(fn, x):
    return fn(x)


@pytest.mark.parametrize("by_address", [True, False])
def test_only_a_kernel_by_address_can_be_a_first_class_argument(by_address):
    kernel = jit(_inner, by_address=by_address)
    signature = types.float64(types.FunctionType(types.float64(types.float64)), types.float64)
    apply = numba.njit(signature)(_apply)
    if by_address:
        assert apply(kernel, 3.0) == 7.0
    else:  # numba refuses it (a parallel loop's episode function needs by_address)
        with pytest.raises(ValueError, match="wrapper address"):
            apply(kernel, 3.0)


def _seven(params, setup, x, y, theta, target_x, target_y, seed, step, ws):
    return 7.0


def _eight(params, setup, x, y, theta, target_x, target_y, seed, step, ws):
    return 8.0


def test_a_package_template_bound_to_a_kernel_outside_the_package_is_never_cached(
    tmp_path, monkeypatch
):
    # its folder's digest cannot see the outside code: cached, the second binding of the
    # same name would load the first's machine code
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("NAVEXP_CACHE_DIR", str(tmp_path))
    got = []
    for hook in (_seven, _eight):
        bound = dict(vars(stage_twice), stage_hook=jit(hook))
        twice = jit(bind(stage_twice._decide_twice, bound, "decide_twice_outside"))
        got.append(twice(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0))
    assert got == [7.0, 8.0]
    assert not list(tmp_path.rglob("*.nbi"))


CALL_FROM_A_KERNEL = """
from navexp.bench.benchmark import compile_parts
from navexp.kernels import geometry
from navexp.kernels.jit import jit
def by_kernel(x):
    return geometry.wrap_angle(x)
print(jit(by_kernel)(7.0))
"""

CALL_FROM_PYTHON = """
from navexp.bench.benchmark import compile_parts
from navexp.kernels import geometry
print(geometry.wrap_angle(7.0), sum(geometry.wrap_angle.python_twin().stats.cache_hits.values()))
"""


def test_a_call_from_python_never_loads_the_kernels_cache(tmp_path):
    # the kernel's cache entry has no Python wrapper; numba's cache key does not tell the
    # builds apart, so a twin that read the kernel's folder would call address 0
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    run = [sys.executable, "-c"]
    by_kernel = subprocess.run(run + [CALL_FROM_A_KERNEL], env=env, capture_output=True, text=True)
    assert by_kernel.returncode == 0, by_kernel.stderr[-2000:]
    assert float(by_kernel.stdout) == pytest.approx(7.0 - 2 * 3.141592653589793)
    folder = kernel_cache_dir(geometry.wrap_angle.py_func).name
    assert list((tmp_path / folder).rglob("*.wrap_angle-*.nbi"))  # the kernel, cached
    hits = []
    for _ in range(2):  # the twin compiled, then loaded from its own folder
        by_python = subprocess.run(
            run + [CALL_FROM_PYTHON], env=env, capture_output=True, text=True
        )
        assert by_python.returncode == 0, by_python.stderr[-2000:]
        angle, loaded = by_python.stdout.split()
        assert float(angle) == pytest.approx(7.0 - 2 * 3.141592653589793)
        hits.append(int(loaded))
    assert hits == [0, 1]
    assert list((tmp_path / f"{folder}-python").rglob("*.wrap_angle-*.nbi"))


CALL_AND_SAY_WHERE = """
from navexp.kernels import geometry
twin = geometry.wrap_angle.python_twin()
print(geometry.wrap_angle(7.0), sum(twin.stats.cache_hits.values()), geometry.__file__)
"""


def test_a_copy_of_the_project_elsewhere_loads_what_this_one_compiled(tmp_path):
    # numba's files lie in the kernel's folder (named by its code), not in a subfolder
    # named by the source folder's path: a second clone compiles nothing, an edit does
    copy = tmp_path / "elsewhere"
    shutil.copytree(ROOT / "navexp", copy / "navexp", ignore=shutil.ignore_patterns("__pycache__"))
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}

    def loads(root):
        proc = subprocess.run(
            [sys.executable, "-c", CALL_AND_SAY_WHERE],
            env={**env, "PYTHONPATH": str(root)},
            cwd=tmp_path,
            capture_output=True,
            text=True,
        )
        assert proc.returncode == 0, proc.stderr[-2000:]
        angle, loaded, where = proc.stdout.split()
        assert float(angle) == pytest.approx(7.0 - 2 * 3.141592653589793)
        assert where == str(root / "navexp" / "kernels" / "geometry.py")
        return int(loaded)

    assert loads(ROOT) == 0  # compiled into the empty cache
    assert loads(copy) == 1
    jit_py = copy / "navexp" / "kernels" / "jit.py"  # which geometry.py imports
    jit_py.write_text(jit_py.read_text() + "\nEDITED = 1\n")
    assert loads(copy) == 0  # the code it uses changed: another folder, compiled again


inner_of_sampling = jit(_inner)  # each compiled by its probe below only
inner_of_episode = jit(_inner)


def sample_probe(x):
    return inner_of_sampling(x) - 1.0


def run_episodes_probe(x):  # named as an episode function is (run_episodes_...)
    return inner_of_episode(x) * 3.0


def test_compile_parts_counts_each_compile_once_by_what_python_called():
    # the benchmark's split of a cold compile: a kernel compiled within another (the
    # inner one within its probe) counts only within it
    for func, part in ((sample_probe, "sampling_s"), (run_episodes_probe, "episode_s")):
        with event.install_recorder("numba:compile") as recorder:
            jit(func)(2.0)  # a new kernel, compiled now
        starts = [t for t, e in recorder.buffer if e.is_start]
        ends = [t for t, e in recorder.buffer if not e.is_start]
        assert len(starts) == 2  # the probe's twin, and the inner kernel within it
        parts = compile_parts(recorder.buffer)
        assert parts[part] == pytest.approx(max(ends) - min(starts))
        assert sum(parts.values()) == parts[part]


def printed_for_each_setting(code: str, variable: str, settings) -> list[str]:
    """What ``code`` prints in a fresh Python for each of ``settings`` of the environment
    variable ``variable`` (None: unset)."""
    env = {k: v for k, v in os.environ.items() if k != variable}
    printed = []
    for setting in settings:
        proc = subprocess.run(
            [sys.executable, "-c", code],
            env=env if setting is None else {**env, variable: setting},
            capture_output=True,
            text=True,
            check=True,
        )
        printed.append(proc.stdout.strip())
    return printed


SCHEME_AFTER_IMPORT = (
    "import navexp; from numba.core import errors; print(type(errors.termcolor()).__name__)"
)


def test_numba_messages_are_plain_unless_the_user_set_the_variable():
    # with colorama installed numba colours every rejected overload's message while it
    # types a kernel (0.7-0.8 s of a cold compile): importing navexp turns that off
    pytest.importorskip("colorama")  # without it numba's messages are plain anyway
    # unset: navexp's default; set (to "", numba's "no"): the user's
    schemes = printed_for_each_setting(
        SCHEME_AFTER_IMPORT, "NUMBA_DISABLE_ERROR_MESSAGE_HIGHLIGHTING", (None, "")
    )
    assert schemes == ["NOPColorScheme", "HighlightColorScheme"]


WAIT_POLICY_AFTER_IMPORT = (
    "import os, navexp; "
    "print(os.environ.get('OMP_WAIT_POLICY'), 'libgomp' in open('/proc/self/maps').read())"
)


@pytest.mark.skipif(not os.path.exists("/proc/self/maps"), reason="needs Linux's /proc")
def test_openmp_threads_sleep_between_calls_unless_the_user_chose():
    # set after the OpenMP runtime is loaded, the variable would do nothing: it must not
    # be loaded yet when navexp's import ends (numba loads it at the first parallel loop)
    seen = printed_for_each_setting(WAIT_POLICY_AFTER_IMPORT, "OMP_WAIT_POLICY", (None, "ACTIVE"))
    assert seen == ["PASSIVE False", "ACTIVE False"]
