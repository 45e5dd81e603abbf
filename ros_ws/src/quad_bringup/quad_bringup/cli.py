"""The command-line options every flight shares, and how a flight prints its pace."""

import argparse


def format_rtf(rtf):
    """
    Return a real-time factor for a progress line (``n/a`` when there is none yet).

    :param rtf: float or None.
    :returns: str.
    """
    return 'n/a' if rtf is None else '%.2f' % rtf


def _or_auto(cast, what):
    """Return an argparse type: ``auto``, or the text as ``cast`` (an error naming ``what``)."""
    def parse(text):
        if text == 'auto':
            return text
        try:
            return cast(text)
        except ValueError:
            raise argparse.ArgumentTypeError('%s or auto (got %r)' % (what, text))
    return parse


_domain_arg = _or_auto(int, 'a ROS domain id')
_rtf_auto_arg = _or_auto(float, 'a real-time factor')


def add_run_arguments(parser, duration_s, rtf, rtf_auto=False):
    """
    Add the options every flight tool shares to an argparse parser.

    ``--duration``, ``--rtf``, ``--run-dir``, ``--domain-id`` and ``--print-graph``.

    :param parser: argparse.ArgumentParser.
    :param duration_s: default sim seconds.
    :param rtf: default real-time factor of the clock.
    :param rtf_auto: ``--rtf`` also takes ``auto`` (the tool measures what the machine
        sustains).
    :returns: the parser.
    """
    parser.add_argument('--duration', type=float, default=duration_s, help='sim seconds')
    parser.add_argument('--rtf', type=_rtf_auto_arg if rtf_auto else float, default=rtf,
                        help='real-time factor of the clock (0: as fast as possible%s)' % (
                            '; auto: what a short lock-step probe of the graph on this '
                            'machine sustains, with a margin' if rtf_auto else ''))
    parser.add_argument('--run-dir', default=None, help='run folder (default runs/<name>)')
    parser.add_argument('--domain-id', type=_domain_arg, default=None,
                        help='ROS_DOMAIN_ID of the graph, or auto (a free one; default: the '
                        'environment\'s, or 0); a domain with a graph running is refused')
    parser.add_argument('--print-graph', action='store_true',
                        help='print the ros2 run command line of every node and exit')
    return parser


def add_vehicle_argument(parser):
    """
    Add ``--vehicle NAME``: every vehicle's file (mass, inertia, limits), over the scenario's.

    :param parser: argparse parser (changed).
    :returns: the parser.
    """
    from quad_core.vehicles import vehicle_names
    parser.add_argument('--vehicle', default=None, metavar='NAME',
                        help='every vehicle\'s file, by name (%s) or path: its mass, inertia '
                        'and limits, in the graph and its offline twin; default: the '
                        'formation file\'s vehicle' % ', '.join(vehicle_names()))
    return parser


def add_physics_argument(parser):
    """
    Add ``--physics native|mujoco``: the simulators' engine, in the graph and the offline twin.

    :param parser: argparse parser (changed).
    :returns: the parser.
    """
    from quad_sim.mujoco_engine import PHYSICS
    parser.add_argument('--physics', default=None, choices=PHYSICS,
                        help='the simulators\' engine, in the graph and its offline twin: native '
                        '(the project\'s RK4) or mujoco (the same vehicle in MuJoCo); default: '
                        'the scenario\'s (a formation file\'s vehicle.physics), else native')
    return parser
