"""Shared pytest fixtures."""
import os

import pytest

from hemo_ros.warmup import warm_up


@pytest.fixture(scope='session', autouse=True)
def compiled_step():
    """Compile the solver's kernels (or load them from numba's cache) before any test.

    Tests that start nodes or command-line tools in subprocesses then find the cache
    written and wait for messages without a first-run compile inside their timeouts.
    """
    return warm_up()


@pytest.fixture(scope='session', autouse=True)
def state_cache_dir(tmp_path_factory):
    """Settled states cached in a directory of this test session, not the user's cache.

    Inherited by the nodes the tests start (hemo_ros.io.state_cache reads it).
    """
    old = os.environ.get('HEMO_ROS_CACHE_DIR')
    path = tmp_path_factory.mktemp('periodic_states')
    os.environ['HEMO_ROS_CACHE_DIR'] = str(path)
    yield path
    if old is None:
        os.environ.pop('HEMO_ROS_CACHE_DIR', None)
    else:
        os.environ['HEMO_ROS_CACHE_DIR'] = old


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
