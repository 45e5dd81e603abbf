"""Fast DDS shared memory of dead processes (quad_bringup.shm), in a folder of our own."""

import mmap
import os

import pytest

from quad_bringup import shm

pytestmark = pytest.mark.unit


def _touch(path, age_s, now):
    with open(path, 'wb') as f:
        f.write(b'\0' * 4096)
    os.utime(path, (now - age_s, now - age_s))


def test_only_old_fast_dds_files_no_live_process_uses_are_removed(tmp_path):
    now = 1_000_000.0
    names = {'fastrtps_0a1b': 120, 'fastrtps_0a1b_el': 120, 'sem.fastrtps_port7011_mutex': 90,
             'fastrtps_port7011': 61, 'fastrtps_young': 10, 'other_file': 500,
             'fastrtps_used': 300}
    for name, age in names.items():
        _touch(tmp_path / name, age, now)
    used = {str(tmp_path / 'fastrtps_used')}
    old = shm.stale(str(tmp_path), 60.0, used=used, now=now)
    assert old == sorted(str(tmp_path / n) for n in (
        'fastrtps_0a1b', 'fastrtps_0a1b_el', 'sem.fastrtps_port7011_mutex', 'fastrtps_port7011'))
    assert shm.stale(str(tmp_path / 'missing')) == []


def test_a_file_a_live_process_maps_or_holds_open_is_kept(tmp_path):
    now = os.path.getmtime(tmp_path)
    for name in ('fastrtps_mapped', 'fastrtps_open', 'fastrtps_dead'):
        _touch(tmp_path / name, 3600, now)
    with open(tmp_path / 'fastrtps_mapped', 'r+b') as f:
        mapped = mmap.mmap(f.fileno(), 4096)
    held = open(tmp_path / 'fastrtps_open', 'rb')
    try:
        used = shm.in_use(str(tmp_path))
        assert {str(tmp_path / 'fastrtps_mapped'), str(tmp_path / 'fastrtps_open')} <= used
        assert str(tmp_path / 'fastrtps_dead') not in used
        assert shm.remove_stale(str(tmp_path), 0.0) == 1
        assert sorted(os.listdir(tmp_path)) == ['fastrtps_mapped', 'fastrtps_open']
    finally:
        mapped.close()
        held.close()
