"""Shared pytest fixtures."""
import os

import pytest

from hemo_ros.solver.warmup import warm_up


@pytest.fixture(scope='session', autouse=True)
def compiled_step():
    """Compile the solver's kernels (or load them from numba's cache) before any test.

    Tests that start nodes or command-line tools in subprocesses then find the cache
    written and wait for messages without a first-run compile inside their timeouts.
    """
    return warm_up()


# ---- ROS ------------------------------------------------------------------------------
@pytest.fixture(scope='session')
def ros_domain_id():
    """A ROS_DOMAIN_ID private to this test process, inherited by the nodes it starts.

    Derived from the pid (1..100, inside Linux's safe range 0..101) so parallel test runs on
    the same machine do not hear each other; discovery is limited to localhost.
    """
    old = {k: os.environ.get(k) for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')}
    domain = str(1 + os.getpid() % 100)
    os.environ['ROS_DOMAIN_ID'] = domain
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    yield int(domain)
    for k, v in old.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def pytest_configure(config):
    """Register the 'slow' marker (tests over ~10 s; still run by the default command)."""
    config.addinivalue_line('markers', 'slow: long-running validation test (under ~60 s)')
