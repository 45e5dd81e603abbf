"""Vehicle files: every shipped one loads, its numbers are physical, a bad file is refused."""

import pytest
import yaml

from quad_core.config import ConfigError
from quad_core.vehicles import DEFAULT_VEHICLE, NUMBERS, load_vehicle, vehicle_names


def test_every_shipped_vehicle_loads_with_every_number():
    """The four vehicles, each with all its numbers; the thesis's values where it gives them."""
    assert vehicle_names() == ['crazyflie2', 'iris', 'thesis_ch2', 'thesis_ch3']
    for name in vehicle_names():
        v = load_vehicle(name)
        assert set(NUMBERS) <= set(v) and v['name'] == name and v['sources']
        # every rotor limit lifts the vehicle
        assert v['max_thrust_n'] > v['mass_kg'] * 9.81, name
    assert load_vehicle(DEFAULT_VEHICLE)['mass_kg'] == 3.5
    ch3 = load_vehicle('thesis_ch3')
    assert ch3['mass_kg'] == 0.85 and ch3['inertia_kgm2'] == (0.04856, 0.04856, 0.09801)
    cf = load_vehicle('crazyflie2')
    assert cf['mass_kg'] == 0.027 and cf['inertia_kgm2'] == (2.3951e-5, 2.3951e-5, 3.2347e-5)
    # the published thrust-to-weight ratio of gym-pybullet-drones' cf2x.urdf
    assert cf['max_thrust_n'] / (cf['mass_kg'] * 9.81) == pytest.approx(2.25, abs=0.01)


def test_the_physical_vehicles_satisfy_the_triangle_inequality_and_the_thesis_does_not():
    """Jx + Jy >= Jz for every vehicle but the thesis's Chapter 3 one (docs/theory.md)."""
    for name in vehicle_names():
        jx, jy, jz = load_vehicle(name)['inertia_kgm2']
        assert (jx + jy >= jz) == (name != 'thesis_ch3'), name


@pytest.mark.parametrize('body, msg', [
    ('mass_kg: -1\n', "'mass_kg' must be a number > 0"),
    ('wings: 2\n', "unknown key 'wings'"),
    ('inertia_kgm2: [1, 2]\n', "'inertia_kgm2' must be 3 numbers"),
])
def test_a_bad_vehicle_file_names_the_file_and_key(tmp_path, body, msg):
    """A malformed file is refused with its path and key; an unknown name lists the known."""
    good = dict(mass_kg=1.0, inertia_kgm2=[1, 1, 1], max_thrust_n=20.0, max_torque_nm=1.0,
                arm_length_m=0.2, collision_radius_m=0.3)
    doc = dict(good, **yaml.safe_load(body))
    path = tmp_path / 'v.yaml'
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError) as e:
        load_vehicle(str(path))
    assert str(path) in str(e.value) and msg in str(e.value)
    with pytest.raises(ConfigError, match='known: crazyflie2, iris'):
        load_vehicle('nope')
