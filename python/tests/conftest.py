"""Shared helpers of the package's tests: the kpe_node binary (KPE_BIN, which the Rust test
that runs this suite sets) and small cameras."""

import os
import shutil

import pytest

import kpe_node


@pytest.fixture(scope="session")
def kpe_bin():
    path = os.environ.get("KPE_BIN") or shutil.which("kpe_node")
    if not path:
        pytest.fail("set KPE_BIN to the kpe_node binary (cargo test --release sets it)")
    return path


@pytest.fixture
def kitti():
    """KITTI's strong barrel lens (plumb_bob), 1242 x 375."""
    return kpe_node.Camera(
        [721.5377, 0.0, 609.5593, 0.0, 721.5377, 172.854, 0.0, 0.0, 1.0],
        [-0.369, 0.197, 1.35e-3, 5.7e-4, -0.0677],
        "plumb_bob",
        1242,
        375,
    )


@pytest.fixture
def pinhole():
    return kpe_node.Camera([500.0, 0, 320.0, 0, 480.0, 240.0, 0, 0, 1], [], "", 640, 480)
