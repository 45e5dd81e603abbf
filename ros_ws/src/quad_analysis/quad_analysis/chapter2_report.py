"""
Chapter 2 figures (thesis Figures 2.2-2.5) of a flight, the node graph's beside offline's.

Figure 2.2 p - pd, Figure 2.3 the thrust f, Figure 2.4 psi - psi_d, Figure 2.5 the torque
tau; graph solid, offline dashed (no rclpy).
"""

import os

import numpy as np

from quad_core.rotations import wrap_angle

from .plotting import plt


def arrays(t, p, psi, thrust, torque, reference):
    """
    Return the arrays the figures draw.

    :param t: sample times (s).
    :param p: positions (n, 3).
    :param psi: yaw angles (n,).
    :param thrust: thrust (n,).
    :param torque: torques (n, 3).
    :param reference: trajectory with ``sample(t)``.
    :returns: dict ``t, e_p, e_psi, thrust, torque``.
    """
    ref = [reference.sample(x) for x in t]
    return {'t': np.asarray(t), 'e_p': np.asarray(p) - np.array([r.p for r in ref]),
            'e_psi': wrap_angle(np.asarray(psi) - np.array([r.psi for r in ref])),
            'thrust': np.asarray(thrust), 'torque': np.asarray(torque)}


def plot(graph, offline, out_dir):
    """
    Write the figures as PNG files.

    :param graph: :func:`arrays` of the node-graph run, or None.
    :param offline: :func:`arrays` of the offline run, or None.
    :param out_dir: folder.
    :returns: list of file names.
    """
    runs = [(r, style) for r, style in ((graph, '-'), (offline, '--')) if r is not None]
    names = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, name), dpi=110)
        plt.close(fig)
        names.append(name)

    def lines(key, labels, ylabel, title, name):
        fig, ax = plt.subplots(figsize=(7, 4))
        for r, style in runs:
            y = np.atleast_2d(r[key].T).T if r[key].ndim == 1 else r[key]
            for j in range(y.shape[1]):
                ax.plot(r['t'], y[:, j], style, color='C%d' % j,
                        label=labels[j] if style == runs[0][1] else None)
        ax.set_xlabel('t (s)')
        ax.set_ylabel(ylabel)
        ax.set_title(title + ('; dashed: offline' if len(runs) > 1 else ''))
        ax.legend()
        save(fig, name)
    lines('e_p', ['p1 - pd1', 'p2 - pd2', 'p3 - pd3'], 'position error (m)',
          'Figure 2.2: p - pd', 'fig2_2_position_error.png')
    lines('thrust', ['f'], 'f (N)', 'Figure 2.3: thrust f', 'fig2_3_thrust.png')
    lines('e_psi', ['psi - psi_d'], 'yaw error (rad)', 'Figure 2.4: psi - psi_d',
          'fig2_4_yaw_error.png')
    lines('torque', ['tau1', 'tau2', 'tau3'], 'tau (N m)', 'Figure 2.5: torque tau',
          'fig2_5_torque.png')
    return names
