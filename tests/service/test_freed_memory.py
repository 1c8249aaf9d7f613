"""The service keeps freed heap pages for the next request (service.core.FreedMemory)."""

import ctypes
import resource

import numpy as np
import pytest

from service.core import FreedMemory

glibc_only = pytest.mark.skipif(getattr(ctypes.CDLL(None), "mallopt", None) is None, reason="the C library has no mallopt (not glibc)")


def _faults_of_a_frame_sized_working_set() -> int:
    """Minor page faults of allocating, filling and freeing four arrays of 8-32 MB together (a
    1280 x 720 frame's points and their copies are of that size)."""
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    blocks = [np.ones(count) for count in (3_000_000, 1_000_000, 2_500_000, 4_000_000)]
    del blocks
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before


@glibc_only
def test_a_freed_working_set_is_reused_without_page_faults():
    """glibc's defaults fault the whole working set in again each time (about 2,000 faults here:
    the freed top of the heap goes back to the system); kept, the second time faults nothing."""
    FreedMemory().reuse()
    _faults_of_a_frame_sized_working_set()  # the heap grows once
    assert _faults_of_a_frame_sized_working_set() < 100


@glibc_only
def test_freed_pages_go_back_only_above_the_kept_resident_size():
    assert FreedMemory(kept_bytes=1 << 50).release() is False
    assert FreedMemory(kept_bytes=0).release() is True
    assert FreedMemory().resident_bytes() > 10 * 1024 * 1024  # an interpreter with numpy: tens of MB
