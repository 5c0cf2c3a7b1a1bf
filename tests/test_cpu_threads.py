"""XLA's CPU pool is sized by FLEXITUBE_CPU_THREADS before JAX creates its client
(flexitube._cpu_threads), without leaving any thread pinned to fewer CPUs.

Fresh interpreters: the pool size is fixed when the CPU client is created, once per process.
"""

import os
import subprocess
import sys

import pytest

from flexitube._cpu_threads import requested_threads
from flexitube.errors import ParameterError

LINUX_MULTI = hasattr(os, "sched_getaffinity") and len(os.sched_getaffinity(0)) >= 2

PROBE = """
import os, collections
import flexitube
from flexitube._jax import CPU_POOL_SIZED, jnp
(jnp.arange(1000.0) * 2).block_until_ready()
tasks = os.listdir("/proc/self/task")
names = collections.Counter(open(f"/proc/self/task/{t}/comm").read().strip() for t in tasks)
narrow = [t for t in tasks if os.sched_getaffinity(int(t)) != os.sched_getaffinity(0)]
print(CPU_POOL_SIZED, names["tf_XLAEigen"], len(narrow), len(os.sched_getaffinity(0)))
"""


def _probe(value):
    env = dict(os.environ, FLEXITUBE_CPU_THREADS=value)
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True,
                         text=True, timeout=120, check=True).stdout.split()
    return out[0] == "True", int(out[1]), int(out[2]), int(out[3])


@pytest.mark.parametrize("value, expected", [("1", 1), (" 3 ", 3), ("all", None),
                                             ("ALL", None)])
def test_requested_threads(monkeypatch, value, expected):
    monkeypatch.setenv("FLEXITUBE_CPU_THREADS", value)
    assert requested_threads() == expected


def test_default_is_one_thread(monkeypatch):
    monkeypatch.delenv("FLEXITUBE_CPU_THREADS", raising=False)
    assert requested_threads() == 1


@pytest.mark.parametrize("value", ["0", "-2", "two", "1.5"])
def test_bad_value_names_the_variable(monkeypatch, value):
    monkeypatch.setenv("FLEXITUBE_CPU_THREADS", value)
    with pytest.raises(ParameterError, match="FLEXITUBE_CPU_THREADS: must be a positive "
                                             "integer or 'all'"):
        requested_threads()


@pytest.mark.skipif(not LINUX_MULTI, reason="needs Linux CPU affinity and >= 2 CPUs")
def test_one_thread_pool_and_no_pinned_threads():
    sized, pool, narrow, cpus = _probe("1")
    assert sized and pool == 1
    # every thread (XLA's compiler workers included) got the full CPU set back
    assert narrow == 0
    sized, pool, narrow, cpus = _probe("all")
    assert not sized and pool == cpus and narrow == 0


def test_bad_value_in_the_cli_is_one_line_exit_2(tmp_path):
    exe = os.path.join(os.path.dirname(sys.executable), "flexitube")
    if not os.path.exists(exe):
        pytest.skip("console script not installed")
    env = dict(os.environ, FLEXITUBE_CPU_THREADS="many")
    res = subprocess.run([exe, "--help"], env=env, capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert lines == ["flexitube: error: FLEXITUBE_CPU_THREADS: must be a positive integer "
                     "or 'all', got 'many'"]
